// Simulation ground truth per rangefinder (format/truth.md), written beside a
// simulated capture and never inside it: the true depth and true projector
// coordinate of every pixel, what lit it, and the true camera pose.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "polescan/geometry/rigid3.h"
#include "polescan/util/provenance.h"

namespace polescan {

// Per-pixel flags of the truth (bit values).
enum TruthFlag : std::uint8_t {
  kTruthHit = 1,          // the pixel's ray hits the subject
  kTruthLit = 2,          // the rangefinder's own projector lights the point (in its field, unshadowed, front-facing)
  kTruthShadowed = 4,     // hit, inside the own projector's field, but not lit by it (shadow or back-facing)
  kTruthInterfered = 8,   // another projector of the same time slot also lights the point
  kTruthSkin = 16,        // the point is skin (subsurface scattering applies)
  kTruthTarget = 32,      // the point is on a calibration target
};

struct RangefinderTruth {
  std::string id;
  int width = 0, height = 0;
  Rigid3d world_from_camera;       // the true pose (the bundle holds only the nominal one)
  Rigid3d camera_from_projector;   // the true one
  std::vector<float> depth_mm;     // [row][column] z in the camera frame of the hit point; NaN: no hit
  std::vector<float> projector_u;  // [row][column] own projector pixel coordinates of the point; NaN: not lit
  std::vector<float> projector_v;
  std::vector<std::uint8_t> flags; // [row][column] TruthFlag bits
};

// Writes truth for every rangefinder to one HDF5 file (atomically).
void WriteRangeTruth(const std::string& path, const std::vector<RangefinderTruth>& truth, const Provenance& provenance);
// Reads it back; errors name the file and dataset.
std::vector<RangefinderTruth> ReadRangeTruth(const std::string& path);

}  // namespace polescan
