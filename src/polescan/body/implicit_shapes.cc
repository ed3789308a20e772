#include "polescan/body/internal/implicit_shapes.h"

#include <algorithm>
#include <cmath>

#include "polescan/util/error.h"

namespace polescan::body_shapes {

// ---- Profile ----

Profile::Profile(std::vector<double> knots, std::vector<std::vector<double>> values)
    : knots_(std::move(knots)), num_channels_(int(values.size())) {
  const std::size_t n = knots_.size();
  if (n < 1 || num_channels_ < 1 || num_channels_ > kMaxChannels) throw InternalError("profile: bad size");
  for (std::size_t i = 1; i < n; ++i) {
    if (!(knots_[i] > knots_[i - 1])) throw InternalError("profile: knots must increase");
  }
  value_.assign(n, {});
  slope_.assign(n, {});
  for (int c = 0; c < num_channels_; ++c) {
    const auto& y = values[std::size_t(c)];
    if (y.size() != n) throw InternalError("profile: channel size");
    for (std::size_t i = 0; i < n; ++i) value_[i][std::size_t(c)] = y[i];
    if (n == 1) continue;
    std::vector<double> delta(n - 1), h(n - 1);
    for (std::size_t i = 0; i + 1 < n; ++i) {
      h[i] = knots_[i + 1] - knots_[i];
      delta[i] = (y[i + 1] - y[i]) / h[i];
    }
    for (std::size_t i = 0; i < n; ++i) {
      double m;
      if (i == 0) {
        m = delta[0];
      } else if (i == n - 1) {
        m = delta[n - 2];
      } else if (delta[i - 1] * delta[i] <= 0) {
        m = 0;  // a local extremum: flat, so the curve does not overshoot
      } else {
        // Weighted harmonic mean (Fritsch-Butland, as in PCHIP).
        const double w1 = 2 * h[i] + h[i - 1], w2 = h[i] + 2 * h[i - 1];
        m = (w1 + w2) / (w1 / delta[i - 1] + w2 / delta[i]);
      }
      slope_[i][std::size_t(c)] = m;
    }
    // End slopes: keep them from overshooting their interval (Fritsch-Carlson).
    if (n > 2) {
      for (std::size_t i : {std::size_t(0), n - 1}) {
        const double d = delta[i == 0 ? 0 : n - 2];
        double& m = slope_[i][std::size_t(c)];
        if (d == 0) m = 0;
        else if (m / d > 3) m = 3 * d;
      }
    }
  }
}

std::array<double, Profile::kMaxChannels> Profile::operator()(double t) const {
  std::array<double, kMaxChannels> out{};
  const std::size_t n = knots_.size();
  if (n == 1 || t <= knots_.front()) return value_.front();
  if (t >= knots_.back()) return value_.back();
  std::size_t i = 0;
  while (i + 2 < n && t >= knots_[i + 1]) ++i;
  const double h = knots_[i + 1] - knots_[i];
  const double s = (t - knots_[i]) / h;
  const double s2 = s * s, s3 = s2 * s;
  const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
  for (int c = 0; c < num_channels_; ++c) {
    const std::size_t k = std::size_t(c);
    out[k] = h00 * value_[i][k] + h10 * h * slope_[i][k] + h01 * value_[i + 1][k] + h11 * h * slope_[i + 1][k];
  }
  return out;
}

// ---- TaperedSegment ----

TaperedSegment::TaperedSegment(const Eigen::Vector3d& start, const Eigen::Vector3d& end, const Eigen::Vector3d& e1_hint,
                               const std::vector<SegmentKnot>& knots, double start_cap, double end_cap)
    : start_(start), start_cap_(start_cap), end_cap_(end_cap) {
  const Eigen::Vector3d d = end - start;
  length_ = d.norm();
  if (!(length_ > 0)) throw InternalError("segment: zero length");
  axis_ = d / length_;
  e1_ = e1_hint - e1_hint.dot(axis_) * axis_;
  if (e1_.norm() < 1e-6) throw InternalError("segment: e1 hint parallel to the axis");
  e1_.normalize();
  e2_ = axis_.cross(e1_);
  std::vector<double> t;
  std::vector<std::vector<double>> channels(4);
  for (const SegmentKnot& k : knots) {
    t.push_back(k.t);
    channels[0].push_back(k.r1);
    channels[1].push_back(k.r2);
    channels[2].push_back(k.o1);
    channels[3].push_back(k.o2);
    max_extent_ = std::max({max_extent_, k.r1 + std::abs(k.o1), k.r2 + std::abs(k.o2)});
  }
  profile_ = Profile(t, channels);
}

std::array<double, 4> TaperedSegment::SectionAt(double t) const {
  const auto s = profile_(std::clamp(t, 0.0, 1.0));
  return {s[0], s[1], s[2], s[3]};
}

double TaperedSegment::Evaluate(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d d = p - start_;
  const double s = d.dot(axis_);
  const double t = std::clamp(s / length_, 0.0, 1.0);
  const auto sec = profile_(t);
  const double r1 = sec[0], r2 = sec[1];
  const double u = (d.dot(e1_) - sec[2]) / r1, w = (d.dot(e2_) - sec[3]) / r2;
  const double r = std::min(r1, r2);
  const double beyond = s - t * length_;  // axial distance past an end (0 between them)
  const double cap = (beyond < 0 ? start_cap_ : end_cap_) * r;
  const double a = beyond / cap;
  // q = 1 on the surface; (q - 1) / |grad q| is close to the distance to it
  // in every direction, however unequal the semi-axes.
  const double q = std::sqrt(u * u + w * w + a * a);
  const double gu = u / r1, gw = w / r2, ga = a / cap;
  const double gradient = std::sqrt(gu * gu + gw * gw + ga * ga);
  double f = gradient > 1e-12 * q / r ? (q * q - q) / gradient : -r;
  if (has_floor_) f = SmoothMax(f, floor_z_ - p.z(), floor_blend_);
  return f;
}

Eigen::AlignedBox3d TaperedSegment::Bounds() const {
  const double extent = max_extent_ * std::max({1.0, start_cap_, end_cap_});
  Eigen::AlignedBox3d box(start_);
  box.extend(start_ + length_ * axis_);
  box.min().array() -= extent;
  box.max().array() += extent;
  return box;
}

// ---- Ellipsoid ----

Ellipsoid::Ellipsoid(const Eigen::Vector3d& centre, const Eigen::Vector3d& semi_axes, const Eigen::Matrix3d& axes)
    : centre_(centre), semi_(semi_axes), axes_transposed_(axes.transpose()) {
  if (!(semi_.minCoeff() > 0)) throw InternalError("ellipsoid: semi-axes must be positive");
  inverse_semi_ = semi_.cwiseInverse();
  scale_ = semi_.minCoeff();
}

double Ellipsoid::Evaluate(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d q = (axes_transposed_ * (p - centre_)).cwiseProduct(inverse_semi_);
  const double n = q.norm();
  // (n - 1) / |grad n|, close to the distance to the surface in every direction.
  const double gradient = q.cwiseProduct(inverse_semi_).norm();  // = n |grad n|
  return gradient > 1e-12 * n * inverse_semi_.maxCoeff() ? (n * n - n) / gradient : -scale_;
}

Eigen::AlignedBox3d Ellipsoid::Bounds() const {
  const double r = semi_.maxCoeff();
  return Eigen::AlignedBox3d(centre_.array() - r, centre_.array() + r);
}

// ---- Loft ----

Loft::Loft(const std::vector<LoftLevel>& levels, double bottom_round, double top_round, double smoothing_mm)
    : bottom_round_(bottom_round), top_round_(top_round) {
  if (levels.size() < 2) throw InternalError("loft: needs two levels");
  std::vector<double> z;
  std::vector<std::vector<double>> channels(5);
  for (const LoftLevel& l : levels) {
    z.push_back(l.z);
    channels[0].push_back(l.half_width);
    channels[1].push_back(l.front_depth);
    channels[2].push_back(l.back_depth);
    channels[3].push_back(l.centre_x);
    channels[4].push_back(l.exponent);
  }
  profile_ = Profile(z, channels);
  z0_ = z.front();
  z1_ = z.back();
  const int n = int(std::ceil((z1_ - z0_) / kStep)) + 1;
  rows_.resize(std::size_t(n));
  bounds_.setEmpty();
  // The monotone interpolation is only C1: its curvature jumps at the levels,
  // which shading shows as bands. A Gaussian (sigma smoothing_mm) along z makes
  // the profile smooth to the eye; the fitting loop absorbs the small change of
  // the sections at the levels themselves.
  std::vector<LoftLevel> raw(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) raw[std::size_t(i)] = LevelAt(std::min(z0_ + i * kStep, z1_));
  std::vector<LoftLevel> smooth = raw;
  if (smoothing_mm > 0) {
    const int reach = int(std::ceil(3 * smoothing_mm / kStep));
    std::vector<double> weight(std::size_t(2 * reach + 1));
    for (int k = -reach; k <= reach; ++k) {
      weight[std::size_t(k + reach)] = std::exp(-0.5 * (k * kStep / smoothing_mm) * (k * kStep / smoothing_mm));
    }
    for (int i = 0; i < n; ++i) {
      double sum = 0, a = 0, f = 0, b = 0, c = 0, e = 0;
      for (int k = -reach; k <= reach; ++k) {
        const LoftLevel& l = raw[std::size_t(std::clamp(i + k, 0, n - 1))];
        const double w = weight[std::size_t(k + reach)];
        sum += w;
        a += w * l.half_width;
        f += w * l.front_depth;
        b += w * l.back_depth;
        c += w * l.centre_x;
        e += w * l.exponent;
      }
      smooth[std::size_t(i)] = LoftLevel{raw[std::size_t(i)].z, a / sum, f / sum, b / sum, c / sum, e / sum};
    }
  }
  for (int i = 0; i < n; ++i) {
    const LoftLevel& l = smooth[std::size_t(i)];
    Row& r = rows_[std::size_t(i)];
    r.half_width = l.half_width;
    r.inverse_half_width = 1.0 / l.half_width;
    r.inverse_front = 1.0 / l.front_depth;
    r.inverse_back = 1.0 / l.back_depth;
    r.centre_x = l.centre_x;
    r.exponent = l.exponent;
    r.inverse_exponent = 1.0 / l.exponent;
    r.scale = std::min({l.half_width, l.front_depth, l.back_depth});
    bounds_.extend(Eigen::Vector3d(l.centre_x + l.front_depth, l.half_width, l.z));
    bounds_.extend(Eigen::Vector3d(l.centre_x - l.back_depth, -l.half_width, l.z));
  }
}

LoftLevel Loft::LevelAt(double z) const {
  const double zc = std::clamp(z, z0_, z1_);
  const auto v = profile_(zc);
  return LoftLevel{zc, v[0], v[1], v[2], v[3], v[4]};
}

double Loft::Evaluate(const Eigen::Vector3d& p) const {
  const double position = (std::clamp(p.z(), z0_, z1_) - z0_) / kStep;
  const std::size_t i = std::min(std::size_t(position), rows_.size() - 2);
  const double w = position - double(i);
  const Row& a = rows_[i];
  const Row& b = rows_[i + 1];
  auto mix = [w](double x, double y) { return x + w * (y - x); };
  const double dx = p.x() - mix(a.centre_x, b.centre_x);
  const double u = std::abs(p.y()) * mix(a.inverse_half_width, b.inverse_half_width);
  const double v = std::abs(dx) * (dx > 0 ? mix(a.inverse_front, b.inverse_front) : mix(a.inverse_back, b.inverse_back));
  const double n = mix(a.exponent, b.exponent);
  // (u^n + v^n)^(1/n) = m (1 + (s / m)^n)^(1/n), m = max(u, v), s = min(u, v).
  const double big = std::max(u, v), small = std::min(u, v);
  double section = -mix(a.scale, b.scale);  // on the centre line
  if (big > 0) {
    const double ratio = small / big;
    const double t = std::pow(ratio, n);
    const double radius = big * std::pow(1.0 + t, 1.0 / n);
    // grad radius = ((u / r)^(n-1) / a, (v / r)^(n-1) / d); with B = big / r,
    // B^(n-1) = (r / big) / (1 + t) and (small / r)^(n-1) = B^(n-1) ratio^(n-1).
    const double big_term = (radius / big) / (1.0 + t);
    const double small_term = ratio > 0 ? big_term * t / ratio : 0.0;
    const double inverse_width = mix(a.inverse_half_width, b.inverse_half_width);
    const double inverse_depth = dx > 0 ? mix(a.inverse_front, b.inverse_front) : mix(a.inverse_back, b.inverse_back);
    const double gy = (u >= v ? big_term : small_term) * inverse_width;
    const double gx = (u >= v ? small_term : big_term) * inverse_depth;
    // (r - 1) / |grad r|: close to the distance to the section's outline.
    section = (radius - 1.0) / std::sqrt(gx * gx + gy * gy);
  }
  // Rounded ends: the section shrunk by rho, the height range shrunk by rho,
  // the exact distance to that extrusion, grown back by rho.
  const double rho = p.z() < 0.5 * (z0_ + z1_) ? bottom_round_ : top_round_;
  const double dz = std::max(z0_ - p.z(), p.z() - z1_) + rho;
  const double d2 = section + rho;
  const double outside = std::hypot(std::max(d2, 0.0), std::max(dz, 0.0));
  return std::min(std::max(d2, dz), 0.0) + outside - rho;
}

Eigen::AlignedBox3d Loft::Bounds() const { return bounds_; }

// ---- perimeters ----

double SuperellipsePerimeter(double a, double b, double n) {
  // The quarter arc in two pieces that are graphs with bounded slope: x(y) from
  // (a, 0) to the diagonal point (a, b) 2^(-1/n), then y(x) on to (0, b).
  const int samples = 128;
  const double diagonal = std::pow(0.5, 1.0 / n);
  double length = 0;
  Eigen::Vector2d previous(a, 0);
  for (int i = 1; i <= samples; ++i) {
    const double y = b * diagonal * i / samples;
    const Eigen::Vector2d point(a * std::pow(std::max(1.0 - std::pow(y / b, n), 0.0), 1.0 / n), y);
    length += (point - previous).norm();
    previous = point;
  }
  for (int i = 1; i <= samples; ++i) {
    const double x = a * diagonal * (1.0 - double(i) / samples);
    const Eigen::Vector2d point(x, b * std::pow(std::max(1.0 - std::pow(x / a, n), 0.0), 1.0 / n));
    length += (point - previous).norm();
    previous = point;
  }
  return 4 * length;
}

double EllipsePerimeter(double a, double b) {
  const double h = (a - b) * (a - b) / ((a + b) * (a + b));
  return M_PI * (a + b) * (1 + 3 * h / (10 + std::sqrt(4 - 3 * h)));
}

}  // namespace polescan::body_shapes
