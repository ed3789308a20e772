#include "polescan/calib/surface_point.h"

#include <array>
#include <cmath>
#include <vector>

#include <Eigen/Cholesky>

namespace polescan {

bool SurfacePointOptions::Check(std::string* why) const {
  if (radius_px < 1 || radius_px > 30 || min_points < 6 || min_per_quadrant < 0 || !(max_rms_mm > 0)) {
    *why = "surface point: radius_px in 1..30, min_points >= 6, max_rms_mm > 0";
    return false;
  }
  return true;
}

namespace {

struct DepthSample {
  double du, dv, z;
};

using Basis = Eigen::Matrix<double, 6, 1>;

Basis QuadraticBasis(double du, double dv) {
  Basis b;
  b << 1, du, dv, du * du, du * dv, dv * dv;
  return b;
}

// Least-squares quadratic z(du, dv) over the samples not dropped; false when singular.
bool Fit(const std::vector<DepthSample>& samples, const std::vector<bool>& keep, Basis* coefficients) {
  Eigen::Matrix<double, 6, 6> normal = Eigen::Matrix<double, 6, 6>::Zero();
  Basis rhs = Basis::Zero();
  for (std::size_t k = 0; k < samples.size(); ++k) {
    if (!keep[k]) continue;
    const Basis b = QuadraticBasis(samples[k].du, samples[k].dv);
    normal.noalias() += b * b.transpose();
    rhs.noalias() += b * samples[k].z;
  }
  const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(normal);
  if (ldlt.info() != Eigen::Success || !(ldlt.rcond() > 1e-12)) return false;
  *coefficients = ldlt.solve(rhs);
  return coefficients->allFinite();
}

}  // namespace

bool SurfacePointAt(const RangeImage& image, const Eigen::Vector2d& pixel, const SurfacePointOptions& o,
                    SurfacePoint* out) {
  const int r = o.radius_px;
  const int u0 = int(std::lround(pixel.x())), v0 = int(std::lround(pixel.y()));
  std::vector<DepthSample> samples;
  for (int v = std::max(0, v0 - r - 1); v <= std::min(image.height - 1, v0 + r + 1); ++v) {
    for (int u = std::max(0, u0 - r - 1); u <= std::min(image.width - 1, u0 + r + 1); ++u) {
      const double du = u - pixel.x(), dv = v - pixel.y();
      if (du * du + dv * dv > double(r * r)) continue;
      const std::size_t i = std::size_t(v) * std::size_t(image.width) + std::size_t(u);
      if (!image.IsSubStripe(i)) continue;  // the calibration measures with sub-stripe points only
      samples.push_back({du, dv, double(image.xyz_mm[3 * i + 2])});
    }
  }
  std::vector<bool> keep(samples.size(), true);
  Basis c;
  double rms = 0;
  for (int pass = 0; pass < 2; ++pass) {
    int n = 0;
    std::array<int, 4> quadrant{0, 0, 0, 0};
    for (std::size_t k = 0; k < samples.size(); ++k) {
      if (!keep[k]) continue;
      ++n;
      ++quadrant[std::size_t((samples[k].du >= 0 ? 1 : 0) + (samples[k].dv >= 0 ? 2 : 0))];
    }
    if (n < o.min_points) return false;
    for (int q : quadrant) {
      if (q < o.min_per_quadrant) return false;
    }
    if (!Fit(samples, keep, &c)) return false;
    double sum = 0;
    for (std::size_t k = 0; k < samples.size(); ++k) {
      if (!keep[k]) continue;
      const double e = samples[k].z - c.dot(QuadraticBasis(samples[k].du, samples[k].dv));
      sum += e * e;
    }
    rms = std::sqrt(sum / n);
    if (pass == 1) {
      out->points = n;
      break;
    }
    const double limit = std::max(3 * rms, 0.3);
    for (std::size_t k = 0; k < samples.size(); ++k) {
      keep[k] = std::abs(samples[k].z - c.dot(QuadraticBasis(samples[k].du, samples[k].dv))) <= limit;
    }
  }
  if (!(rms <= o.max_rms_mm)) return false;
  const double z = c[0];
  out->point = image.camera.PixelToRay(pixel) * z;
  out->rms_mm = rms;
  return z > 0;
}

}  // namespace polescan
