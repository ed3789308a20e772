// A simulated capture: a subject in front of a rig, rendered through every
// rangefinder in its time slot, written as a capture bundle; the ground truth
// (true poses, sway, per-pixel depth and projector coordinates, the subject's
// mesh and measurements) goes to a separate truth folder (format/truth.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "polescan/bundle/capture_bundle.h"
#include "polescan/rig/rig.h"
#include "polescan/simulate/render.h"
#include "polescan/simulate/subject.h"
#include "polescan/simulate/sway.h"

namespace polescan {

// How the physical rig differs from its description: poles stand a little off
// their marks and rangefinders sit a little off their nominal mounting. Drawn
// once per session (seeded by rig_id and session_id), so every capture of a
// session, calibration target and subjects alike, sees the same true rig.
struct RigErrorOptions {
  double pole_position_mm = 3.0;   // sigma of each pole's floor position, per axis
  double pole_heading_deg = 0.3;   // sigma of each pole's heading
  double mount_angle_deg = 0.2;    // sigma of each rangefinder's mounting rotation, per axis
  double mount_position_mm = 1.0;  // sigma of each rangefinder's mounting position, per axis
  double scale = 1.0;              // multiplies every sigma; 0: the rig is exactly as described
  bool Check(std::string* why) const;
};

struct AcquireOptions {
  RenderOptions render;
  SwayOptions sway;            // applied to subjects, never to calibration targets
  RigErrorOptions rig_error;
  CaptureWriterOptions writer;
  std::uint64_t seed = 0;      // noise and sway
  std::string subject_id;      // recorded in the bundle
  std::string session_id = "session-1";
  // Simulated captures are dated by this input, not the wall clock, so that the
  // same arguments give the same bytes.
  std::string created_utc = "2026-01-01T00:00:00Z";
  bool Check(std::string* why) const;
};

struct AcquireSummary {
  struct View {
    std::string id;
    int time_slot = 0;
    std::int64_t hit_pixels = 0, lit_pixels = 0, shadowed_pixels = 0, interfered_pixels = 0;
  };
  std::vector<View> views;
  double capture_duration_s = 0;
  double render_seconds = 0;
  double total_seconds = 0;
  std::uint64_t bundle_bytes = 0;
  std::string BriefReport() const;
};

// The true poses of every rangefinder of `physical` (world_from_camera), with
// the session's rig errors applied.
std::vector<Rigid3d> TrueCameraPoses(const Rig& physical, const RigErrorOptions& errors, const std::string& session_id);

// Renders `subject` through `described` (as recorded in the bundle) whose
// rangefinders physically stand as in `physical` (the same rig, or one with
// moved poles; same rangefinder ids) and writes the bundle and truth folder.
// Nothing is written when it fails.
AcquireSummary RunAcquire(const Rig& described, const Rig& physical, const Subject& subject,
                          const AcquireOptions& options, const Provenance& provenance, const std::string& bundle_path,
                          const std::string& truth_folder);

}  // namespace polescan
