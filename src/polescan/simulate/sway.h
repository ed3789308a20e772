// Standing sway: a person cannot stand still. The model is the inverted
// pendulum of quiet standing: the body pivots about the ankles, with
// anterior-posterior (x) and medio-lateral (y) lean angles and a small yaw
// about the vertical, each an Ornstein-Uhlenbeck process (stationary Gaussian,
// exponential autocorrelation). Defaults follow quiet-standing posturography:
// centre-of-mass excursions of a few millimetres RMS, AP larger than ML,
// correlation times around a second.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "polescan/geometry/rigid3.h"

namespace polescan {

struct SwayOptions {
  double ap_rms_mm = 4.0;            // RMS anterior-posterior displacement of the centre of mass
  double ml_rms_mm = 2.5;            // RMS medio-lateral displacement of the centre of mass
  double yaw_rms_deg = 0.3;          // RMS rotation about the vertical axis
  double correlation_time_s = 1.2;   // of each process
  double pivot_height_mm = 80;       // the ankles
  double scale = 1.0;                // multiplies every amplitude; 0 disables sway
  bool within_slot = false;          // move during a slot (each frame its own pose) as well as between slots
  bool Check(std::string* why) const;
};

// world_from_subject at each time (seconds, non-decreasing), for a subject
// whose centre of mass is at `centre_of_mass_height_mm`. Reproducible for a seed.
std::vector<Rigid3d> SampleSway(const SwayOptions& options, double centre_of_mass_height_mm,
                                const std::vector<double>& times_s, std::uint64_t seed);

}  // namespace polescan
