#include "polescan/simulate/sway.h"

#include <cmath>

#include <Eigen/Geometry>

#include "polescan/util/random.h"

namespace polescan {

bool SwayOptions::Check(std::string* why) const {
  if (!(ap_rms_mm >= 0 && ml_rms_mm >= 0 && yaw_rms_deg >= 0 && correlation_time_s > 0 && scale >= 0)) {
    if (why) *why = "sway: amplitudes and scale must be >= 0, correlation_time_s > 0";
    return false;
  }
  return true;
}

std::vector<Rigid3d> SampleSway(const SwayOptions& options, double centre_of_mass_height_mm,
                                const std::vector<double>& times_s, std::uint64_t seed) {
  std::vector<Rigid3d> poses;
  if (options.scale == 0) {
    poses.assign(times_s.size(), Rigid3d());
    return poses;
  }
  const double lever = std::max(100.0, centre_of_mass_height_mm - options.pivot_height_mm);
  const double sigma[3] = {options.scale * options.ap_rms_mm / lever, options.scale * options.ml_rms_mm / lever,
                           options.scale * options.yaw_rms_deg * M_PI / 180};
  Random random(seed);
  double state[3];
  for (int k = 0; k < 3; ++k) state[k] = sigma[k] * random.Normal();  // stationary start
  double previous_time = times_s.empty() ? 0 : times_s.front();
  const Eigen::Vector3d pivot(0, 0, options.pivot_height_mm);
  for (double t : times_s) {
    const double decay = std::exp(-(t - previous_time) / options.correlation_time_s);
    for (int k = 0; k < 3; ++k) state[k] = state[k] * decay + sigma[k] * std::sqrt(1 - decay * decay) * random.Normal();
    previous_time = t;
    // Lean forward (+x) is a rotation about +y; lean left (+y) about -x.
    const Eigen::Matrix3d rotation = (Eigen::AngleAxisd(state[0], Eigen::Vector3d::UnitY()) *
                                      Eigen::AngleAxisd(-state[1], Eigen::Vector3d::UnitX()) *
                                      Eigen::AngleAxisd(state[2], Eigen::Vector3d::UnitZ()))
                                         .toRotationMatrix();
    poses.emplace_back(rotation, pivot - rotation * pivot);
  }
  return poses;
}

}  // namespace polescan
