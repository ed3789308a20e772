// Rig descriptions: poles, the rangefinders on them, their camera and
// projector models, the pattern sequence, timing and time slots.
// JSON form and every field: format/rig.md.
//
// Geometry (world frame: origin on the floor at the rig centre, +Z up, mm):
// a pole stands at position (x, y) and faces heading h (radians from +X
// towards +Y). Its forward axis is f = (cos h, sin h, 0), its right axis
// r = (sin h, -cos h, 0). A rangefinder's camera centre is at
//   (x, y, mount_height) + lateral * r + forward_offset * f,
// looking along f turned by pan (about +Z, positive to the left) and then
// raised by tilt (positive looks up). The projector sits baseline_mm from the
// camera along the camera's up direction ("up") or down ("down"), aimed so
// that its optical axis meets the camera's at convergence_mm.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "polescan/geometry/camera_model.h"
#include "polescan/geometry/rigid3.h"
#include "polescan/rig/sequence.h"

namespace polescan {

struct Pole {
  std::string id;
  Eigen::Vector2d position_mm = Eigen::Vector2d::Zero();  // on the floor, world frame
  double heading_rad = 0;                                 // the direction the pole faces
  double width_mm = 300;                                  // footprint across the heading
  double depth_mm = 265;                                  // footprint along the heading
  double height_mm = 2135;
};

struct Rangefinder {
  std::string id;
  std::string pole;
  int time_slot = 0;             // 0 .. num_time_slots-1; rangefinders of one slot fire together
  // Mounting, as given in the rig description.
  double mount_height_mm = 0;    // camera centre above the floor
  double tilt_rad = 0;           // elevation of the optical axis, positive up
  double pan_rad = 0;            // turn about +Z from the pole heading, positive to the left
  double lateral_mm = 0;         // offset along the pole's right axis
  double forward_offset_mm = 0;  // offset along the pole's forward axis
  double baseline_mm = 330;      // camera centre to projector centre
  bool projector_above = true;   // projector above the camera (along the camera's -y)
  double convergence_mm = 1000;  // distance along the camera axis where the projector axis meets it
  std::string camera_model_name;
  std::string projector_model_name;
  int bit_depth = 8;             // camera sample depth, bits (8 -> uint8 stack, 9..16 -> uint16)
  // Resolved.
  CameraModel camera;
  ProjectorModel projector;
  Rigid3d camera_from_projector;
  Rigid3d world_from_camera;     // nominal, from the mounting above
};

// The optics every rangefinder record carries (the rig's Rangefinder, the
// capture bundle's RangefinderCapture, the range bundle's RangeImage, the
// calibration file's record): camera and projector models, and the
// projector's pose in the camera's frame. Copied from one record to the next.
template <class To, class From>
void CopyRangefinderOptics(const From& from, To* to) {
  to->camera = from.camera;
  to->projector = from.projector;
  to->camera_from_projector = from.camera_from_projector;
}

struct Timing {
  double frame_period_s = 0.5 / 22;  // time from one frame of a sequence to the next
  double exposure_s = 0.02;          // camera exposure per frame
  double slot_gap_s = 0;             // idle time between two time slots
};

struct Rig {
  std::string rig_id;
  std::string description;
  std::vector<Pole> poles;
  std::vector<Rangefinder> rangefinders;
  PatternSequence sequence;
  Timing timing;
  int num_time_slots = 1;
  // The description as canonical JSON (sorted keys, no spaces), stored in bundles.
  std::string canonical_json;

  const Pole& pole(const std::string& id) const;
  int FindRangefinder(const std::string& id) const;  // index or -1
  // Start of a slot and of a frame within it, seconds from capture start.
  double SlotStart(int slot) const;
  double FrameTime(int slot, int frame) const { return SlotStart(slot) + frame * timing.frame_period_s; }
  double CaptureDuration() const { return SlotStart(num_time_slots) - timing.slot_gap_s; }
};

// The time slot whose subject pose frames a fused cloud: the slot of the
// most rangefinders, the lowest of those on ties (polescan-fuse aligns the
// other slots to it; polescan-acquire writes the true surface at its pose).
int ReferenceTimeSlot(const std::vector<int>& slot_of_rangefinder);

// Parses and validates a rig description. Errors name the file and field:
// unknown format version, missing fields, duplicate ids, unknown pole or model
// names, out-of-range values, time slots, poles whose footprints overlap.
Rig ParseRig(const JsonDocument& document);
Rig LoadRig(const std::string& path);

// The nominal camera pose and camera_from_projector of a rangefinder from its
// mounting on its pole.
Rigid3d NominalWorldFromCamera(const Pole& pole, const Rangefinder& rangefinder);
Rigid3d MountedCameraFromProjector(const Rangefinder& rangefinder);

constexpr const char* kRigFormatName = "polescan-rig";
constexpr int kRigFormatMajor = 1;

}  // namespace polescan
