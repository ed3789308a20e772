// Building blocks of the body generator's implicit surface. Each shape is a
// field f(p) in millimetres: negative inside, positive outside, zero on the
// surface, and close to a signed distance near the surface (its gradient has
// magnitude at most about 1 there), so that blends measured in millimetres
// mean the same everywhere and the mesher can skip cells far from the surface.
//
// Shapes are combined with SmoothMin (a union whose seam is rounded over a
// width k) and cut with SmoothMax.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace polescan::body_shapes {

// A union with a rounded seam: min(a, b) when |a - b| >= k, else less by up
// to k / 6 (cubic polynomial smooth minimum, C2 continuous). k <= 0: min.
inline double SmoothMin(double a, double b, double k) {
  if (!(k > 0)) return a < b ? a : b;
  const double h = k - (a > b ? a - b : b - a);
  if (h <= 0) return a < b ? a : b;
  const double u = h / k;
  return (a < b ? a : b) - u * u * u * k * (1.0 / 6.0);
}
inline double SmoothMax(double a, double b, double k) { return -SmoothMin(-a, -b, k); }

// Monotone piecewise-cubic interpolation (Fritsch-Carlson) of several
// channels over shared knots: smooth (C1), through every knot, and without
// overshoot between knots, so a profile of radii never bulges past its data.
// Outside the knots the end values hold.
class Profile {
 public:
  static constexpr int kMaxChannels = 6;
  Profile() = default;
  // knots: increasing; values[c][i] is channel c at knot i.
  Profile(std::vector<double> knots, std::vector<std::vector<double>> values);
  int num_channels() const { return num_channels_; }
  const std::vector<double>& knots() const { return knots_; }
  // All channels at t.
  std::array<double, kMaxChannels> operator()(double t) const;
  double Channel(int channel, double t) const { return (*this)(t)[std::size_t(channel)]; }

 private:
  std::vector<double> knots_;
  int num_channels_ = 0;
  // Per knot and channel: value and slope.
  std::vector<std::array<double, kMaxChannels>> value_, slope_;
};

// A limb-like solid around the segment from `start` to `end`: at each axial
// position t in [0, 1] an ellipse with semi-axes r1 along e1 and r2 along e2,
// its centre offset by (o1, o2); the ends are closed by half-ellipsoids whose
// axial semi-axis is cap * min(r1, r2). e1 is `e1_hint` made perpendicular to
// the axis; e2 = axis x e1.
struct SegmentKnot {
  double t;
  double r1, r2;
  double o1 = 0, o2 = 0;
};

class TaperedSegment {
 public:
  TaperedSegment() = default;
  TaperedSegment(const Eigen::Vector3d& start, const Eigen::Vector3d& end, const Eigen::Vector3d& e1_hint,
                 const std::vector<SegmentKnot>& knots, double start_cap = 1.0, double end_cap = 1.0);
  double Evaluate(const Eigen::Vector3d& p) const;
  Eigen::AlignedBox3d Bounds() const;

  const Eigen::Vector3d& start() const { return start_; }
  const Eigen::Vector3d& axis() const { return axis_; }  // unit, start -> end
  const Eigen::Vector3d& e1() const { return e1_; }
  const Eigen::Vector3d& e2() const { return e2_; }
  double length() const { return length_; }
  Eigen::Vector3d PointAt(double t) const { return start_ + t * length_ * axis_; }
  // The ellipse at t: semi-axes and offsets (r1, r2, o1, o2).
  std::array<double, 4> SectionAt(double t) const;

  // A flat floor: the solid is cut at z = floor_z with seam width `blend`.
  void SetFloor(double floor_z, double blend) {
    has_floor_ = true;
    floor_z_ = floor_z;
    floor_blend_ = blend;
  }

 private:
  Eigen::Vector3d start_ = Eigen::Vector3d::Zero(), axis_ = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d e1_ = Eigen::Vector3d::UnitX(), e2_ = Eigen::Vector3d::UnitY();
  double length_ = 1;
  double start_cap_ = 1, end_cap_ = 1;
  Profile profile_;  // channels r1, r2, o1, o2
  double max_extent_ = 0;
  bool has_floor_ = false;
  double floor_z_ = 0, floor_blend_ = 0;
};

// An ellipsoid with semi-axes (a, b, c) along the columns of `axes` (a rotation).
class Ellipsoid {
 public:
  Ellipsoid() = default;
  Ellipsoid(const Eigen::Vector3d& centre, const Eigen::Vector3d& semi_axes,
            const Eigen::Matrix3d& axes = Eigen::Matrix3d::Identity());
  double Evaluate(const Eigen::Vector3d& p) const;
  Eigen::AlignedBox3d Bounds() const;
  const Eigen::Vector3d& centre() const { return centre_; }
  const Eigen::Vector3d& semi_axes() const { return semi_; }

 private:
  Eigen::Vector3d centre_ = Eigen::Vector3d::Zero(), semi_ = Eigen::Vector3d::Ones(), inverse_semi_;
  Eigen::Matrix3d axes_transposed_ = Eigen::Matrix3d::Identity();
  double scale_ = 1;
};

// A vertical loft (the trunk): at height z a superellipse
//   |y / a|^n + |(x - c) / d|^n = 1,  d = front depth for x > c, back depth behind,
// with a, front and back depths, centre c and exponent n interpolated between
// levels (Profile over z, then smoothed along z by a Gaussian of sigma
// smoothing_mm), from the lowest level to the highest. The ends are rounded
// with radii bottom_round and top_round.
struct LoftLevel {
  double z;
  double half_width;   // a, along y
  double front_depth;  // from the centre line forwards (+x)
  double back_depth;   // from the centre line backwards
  double centre_x;     // c
  double exponent;     // n >= 2: 2 is an ellipse, larger is boxier
};

class Loft {
 public:
  Loft() = default;
  Loft(const std::vector<LoftLevel>& levels, double bottom_round, double top_round, double smoothing_mm = 0);
  double Evaluate(const Eigen::Vector3d& p) const;
  Eigen::AlignedBox3d Bounds() const;
  LoftLevel LevelAt(double z) const;  // interpolated parameters before smoothing (z clamped to the loft)
  double bottom() const { return z0_; }
  double top() const { return z1_; }

 private:
  // Tabulated every kStep mm for speed; linear between table rows.
  static constexpr double kStep = 1.0;
  struct Row {
    double half_width, inverse_half_width, inverse_front, inverse_back, centre_x, exponent, inverse_exponent,
        scale;
  };
  std::vector<Row> rows_;
  double z0_ = 0, z1_ = 0;
  double bottom_round_ = 0, top_round_ = 0;
  Profile profile_;
  Eigen::AlignedBox3d bounds_;
};

// Perimeter of the superellipse |x / a|^n + |y / b|^n = 1 (numerically, to
// about 1e-5 relative for n <= 4).
double SuperellipsePerimeter(double a, double b, double n);
// Perimeter of an ellipse with semi-axes a and b (Ramanujan's second formula).
double EllipsePerimeter(double a, double b);

}  // namespace polescan::body_shapes
