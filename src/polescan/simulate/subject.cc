#include "polescan/simulate/subject.h"

#include <algorithm>
#include <cmath>

#include <opencv2/aruco.hpp>

#include "polescan/util/error.h"
#include "polescan/util/random.h"

namespace polescan {

double Subject::CentreOfMassHeight() const {
  // An upright body's centre of mass sits at about 55% of its height.
  return 0.55 * (mesh_.Max().z() - std::max(0.0, mesh_.Min().z()));
}

namespace {

// ---- smooth 3-D value noise for skin ---------------------------------------

double LatticeValue(std::int64_t x, std::int64_t y, std::int64_t z, std::uint64_t seed) {
  std::uint64_t h = seed ^ (std::uint64_t(x) * 0x9e3779b97f4a7c15ULL) ^ (std::uint64_t(y) * 0xc2b2ae3d27d4eb4fULL) ^
                    (std::uint64_t(z) * 0x165667b19e3779f9ULL);
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdULL;
  h ^= h >> 33;
  h *= 0xc4ceb9fe1a85ec53ULL;
  h ^= h >> 33;
  return double(h >> 11) * 0x1.0p-53 * 2.0 - 1.0;  // uniform in [-1, 1)
}

double Fade(double t) { return t * t * t * (t * (t * 6 - 15) + 10); }

double ValueNoise(const Eigen::Vector3d& p, double scale, std::uint64_t seed) {
  const Eigen::Vector3d q = p / scale;
  const double fx = std::floor(q.x()), fy = std::floor(q.y()), fz = std::floor(q.z());
  const std::int64_t ix = std::int64_t(fx), iy = std::int64_t(fy), iz = std::int64_t(fz);
  const double tx = Fade(q.x() - fx), ty = Fade(q.y() - fy), tz = Fade(q.z() - fz);
  double result = 0;
  for (int dz = 0; dz < 2; ++dz) {
    for (int dy = 0; dy < 2; ++dy) {
      for (int dx = 0; dx < 2; ++dx) {
        const double w = (dx ? tx : 1 - tx) * (dy ? ty : 1 - ty) * (dz ? tz : 1 - tz);
        result += w * LatticeValue(ix + dx, iy + dy, iz + dz, seed);
      }
    }
  }
  return result;
}

class SkinSubject : public Subject {
 public:
  SkinSubject(TriangleMesh mesh, const SkinOptions& options, std::string description, nlohmann::json truth,
              int hair_label, double hair_above_z)
      : options_(options), truth_(std::move(truth)), hair_label_(hair_label), hair_above_z_(hair_above_z) {
    mesh_ = std::move(mesh);
    kind_ = CaptureKind::kSubject;
    description_ = std::move(description);
  }

  SurfaceReflectance Reflectance(const Eigen::Vector3d& point, int face, const Footprint&) const override {
    SurfaceReflectance r;
    if (IsHair(face, point)) {
      r.rgb = Eigen::Vector3d::Constant(options_.hair_reflectance);
      r.laser = options_.hair_reflectance;
      return r;
    }
    // Three octaves (6 cm, 2 cm, 6 mm); value noise of this kind has an RMS of
    // about 0.3, hence the normalisation.
    const std::uint64_t seed = options_.seed;
    const double n = (0.6 * ValueNoise(point, 60.0, seed) + 0.3 * ValueNoise(point, 20.0, seed + 1) +
                      0.1 * ValueNoise(point, 6.0, seed + 2)) / 0.24;
    const double factor = std::clamp(1.0 + options_.variation * n, 0.5, 1.5);
    r.rgb = (options_.rgb * factor).cwiseMin(1.0);
    r.laser = std::min(1.0, options_.laser * factor);
    r.skin = options_.subsurface;
    return r;
  }

  nlohmann::json TruthJson() const override { return truth_; }

 private:
  bool IsHair(int face, const Eigen::Vector3d& point) const {
    if (hair_label_ < 0 || mesh_.vertex_labels.empty() || point.z() < hair_above_z_) return false;
    const auto& f = mesh_.faces[std::size_t(face)];
    return mesh_.vertex_labels[std::size_t(f[0])] == hair_label_;
  }
  SkinOptions options_;
  nlohmann::json truth_;
  int hair_label_;
  double hair_above_z_;
};

// ---- ChArUco charts ---------------------------------------------------------

const cv::Ptr<cv::aruco::Dictionary>& Dictionary() {
  static const cv::Ptr<cv::aruco::Dictionary> dictionary = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_1000);
  return dictionary;
}

// 6 x 6 cells: black border, 4 x 4 bits (1 = white), row 0 at the top.
std::array<unsigned char, 36> MarkerCells(int id) {
  const cv::Mat bits = cv::aruco::Dictionary::getBitsFromByteList(Dictionary()->bytesList.rowRange(id, id + 1), 4);
  std::array<unsigned char, 36> cells{};
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) cells[std::size_t((r + 1) * 6 + c + 1)] = bits.at<unsigned char>(r, c) ? 1 : 0;
  }
  return cells;
}

// Every marker's cells, computed once (thread-safe static initialisation).
const std::array<unsigned char, 36>& CachedMarkerCells(int id) {
  static const std::vector<std::array<unsigned char, 36>> cache = [] {
    std::vector<std::array<unsigned char, 36>> all;
    for (int i = 0; i < Dictionary()->bytesList.rows; ++i) all.push_back(MarkerCells(i));
    return all;
  }();
  return cache.at(std::size_t(id));
}

nlohmann::json ChartPointJson(int row, int column, int columns, const Eigen::Vector3d& p) {
  return {{"id", row * columns + column}, {"row", row}, {"column", column}, {"point_in_world_mm", {p.x(), p.y(), p.z()}}};
}

// A printed chart's reflectance at chart point (s, t), box-filtered over the
// pixel footprint (du, dv), whose extents are measured along the chart's s and
// t directions (unit vectors, same frame as du and dv).
SurfaceReflectance PrintedChart(const ChartLayout& chart, double s, double t, const Eigen::Vector3d& du,
                                const Eigen::Vector3d& dv, const Eigen::Vector3d& s_axis, const Eigen::Vector3d& t_axis) {
  const double ds = std::abs(du.dot(s_axis)) + std::abs(dv.dot(s_axis));
  const double dt = std::abs(du.dot(t_axis)) + std::abs(dv.dot(t_axis));
  const double value = chart.AverageReflectance(s - 0.5 * ds, s + 0.5 * ds, t - 0.5 * dt, t + 0.5 * dt);
  SurfaceReflectance r;
  r.calibration_target = true;
  r.rgb = Eigen::Vector3d::Constant(value);
  r.laser = value;
  return r;
}

// Unprinted target surface (caps, edges, back).
SurfaceReflectance PlainTarget(double value) {
  SurfaceReflectance r;
  r.calibration_target = true;
  r.rgb = Eigen::Vector3d::Constant(value);
  r.laser = value;
  return r;
}

double Overlap(double a0, double a1, double b0, double b1) { return std::max(0.0, std::min(a1, b1) - std::max(a0, b0)); }

}  // namespace

// Squares (column j from s = 0, row i from t = 0) are black when i + j is
// even; white squares hold markers numbered in order of (i, j).
double ChartLayout::AverageReflectance(double s0, double s1, double t0, double t1) const {
  const double width = columns * square_s_mm;
  if (s1 - s0 <= 0 || t1 - t0 <= 0) return Reflectance(0.5 * (s0 + s1), 0.5 * (t0 + t1));
  if (wraps) {
    const double shift = std::floor(s0 / width) * width;
    s0 -= shift;
    s1 -= shift;
    if (s1 > width) {
      const double a = (width - s0) * (t1 - t0), b = (s1 - width) * (t1 - t0);
      return (a * AverageReflectance(s0, width, t0, t1) + b * AverageReflectance(0, s1 - width, t0, t1)) / (a + b);
    }
  }
  const double marker_side = marker_fraction * std::min(square_s_mm, square_t_mm);
  const double cell = marker_side / 6.0;
  double sum = 0;
  const int j0 = int(std::floor(s0 / square_s_mm)), j1 = int(std::floor(s1 / square_s_mm));
  const int i0 = int(std::floor(t0 / square_t_mm)), i1 = int(std::floor(t1 / square_t_mm));
  for (int i = i0; i <= i1; ++i) {
    for (int j = j0; j <= j1; ++j) {
      const double qs0 = j * square_s_mm, qs1 = qs0 + square_s_mm, qt0 = i * square_t_mm, qt1 = qt0 + square_t_mm;
      const double area = Overlap(s0, s1, qs0, qs1) * Overlap(t0, t1, qt0, qt1);
      if (area <= 0) continue;
      if (i < 0 || j < 0 || i >= rows || j >= columns) {
        sum += area * white;  // outside the chart: unprinted
        continue;
      }
      if ((i + j) % 2 == 0) {
        sum += area * black;
        continue;
      }
      // A white square with its marker in the middle.
      const int id = (i * columns + j) / 2;
      const std::array<unsigned char, 36>& cells = CachedMarkerCells(id);
      const double ms0 = 0.5 * (qs0 + qs1) - 0.5 * marker_side, mt_top = 0.5 * (qt0 + qt1) + 0.5 * marker_side;
      double marker_area = 0, marker_sum = 0;
      for (int r = 0; r < 6; ++r) {
        for (int c = 0; c < 6; ++c) {
          const double cs0 = ms0 + c * cell, ct1 = mt_top - r * cell;
          const double a = Overlap(s0, s1, cs0, cs0 + cell) * Overlap(t0, t1, ct1 - cell, ct1);
          marker_area += a;
          marker_sum += a * (cells[std::size_t(r * 6 + c)] ? white : black);
        }
      }
      sum += marker_sum + (area - marker_area) * white;
    }
  }
  return sum / ((s1 - s0) * (t1 - t0));
}

double ChartLayout::Reflectance(double s, double t) const {
  const double e = 1e-6;
  return AverageReflectance(s - e, s + e, t - e, t + e);
}

namespace {

class CylinderTargetSubject : public Subject {
 public:
  explicit CylinderTargetSubject(const CylinderTargetOptions& o) : options_(o) {
    if (o.diameter_mm <= 0 || o.height_mm <= 0 || o.columns < 4 || o.columns % 2 || o.rows < 2 || o.facets < 16) {
      throw InputError("cylinder target: diameter and height must be positive, columns even and >= 4, rows >= 2");
    }
    kind_ = CaptureKind::kCalibrationTarget;
    radius_ = 0.5 * o.diameter_mm;
    chart_.columns = o.columns;
    chart_.rows = o.rows;
    chart_.square_s_mm = 2 * M_PI * radius_ / o.columns;
    chart_.square_t_mm = o.height_mm / o.rows;
    chart_.wraps = true;
    if (o.rows * o.columns / 2 > 1000) throw InputError("cylinder target: more than 1000 markers");
    world_from_target_ = Rigid3d(Eigen::AngleAxisd(o.rotation_deg * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
                                 Eigen::Vector3d(o.position_mm.x(), o.position_mm.y(), 0));
    description_ = "calibration cylinder " + std::to_string(int(o.diameter_mm)) + " x " + std::to_string(int(o.height_mm)) + " mm";
    // Side: `facets` quads; caps: fans around a centre vertex.
    const int n = o.facets;
    for (int k = 0; k < n; ++k) {
      const double a = 2 * M_PI * k / n;
      mesh_.vertices.emplace_back(radius_ * std::cos(a), radius_ * std::sin(a), 0.0);
      mesh_.vertices.emplace_back(radius_ * std::cos(a), radius_ * std::sin(a), o.height_mm);
    }
    const int bottom = int(mesh_.vertices.size()), top = bottom + 1;
    mesh_.vertices.emplace_back(0, 0, 0);
    mesh_.vertices.emplace_back(0, 0, o.height_mm);
    for (int k = 0; k < n; ++k) {
      const int b0 = 2 * k, t0 = 2 * k + 1, b1 = 2 * ((k + 1) % n), t1 = b1 + 1;
      mesh_.faces.push_back({b0, b1, t1});
      mesh_.faces.push_back({b0, t1, t0});
      mesh_.faces.push_back({bottom, b1, b0});
      mesh_.faces.push_back({top, t0, t1});
    }
    mesh_.Transform(world_from_target_);
  }

  SurfaceReflectance Reflectance(const Eigen::Vector3d& point, int face, const Footprint& footprint) const override {
    if (face % 4 >= 2) return PlainTarget(chart_.white);  // the caps
    const Eigen::Vector3d p = world_from_target_.Inverse() * point;
    double angle = std::atan2(p.y(), p.x());
    if (angle < 0) angle += 2 * M_PI;
    const Eigen::Matrix3d r_inv = world_from_target_.rotation.transpose();
    return PrintedChart(chart_, radius_ * angle, p.z(), r_inv * footprint.du, r_inv * footprint.dv,
                        Eigen::Vector3d(-std::sin(angle), std::cos(angle), 0), Eigen::Vector3d::UnitZ());
  }

  nlohmann::json TruthJson() const override {
    nlohmann::json points = nlohmann::json::array();
    for (int i = 1; i < chart_.rows; ++i) {
      for (int j = 0; j < chart_.columns; ++j) {
        const double angle = j * chart_.square_s_mm / radius_;
        const Eigen::Vector3d p = world_from_target_ * Eigen::Vector3d(radius_ * std::cos(angle), radius_ * std::sin(angle),
                                                                      i * chart_.square_t_mm);
        points.push_back(ChartPointJson(i, j, chart_.columns, p));
      }
    }
    return {{"target", "cylinder"},
            {"diameter_mm", options_.diameter_mm},
            {"height_mm", options_.height_mm},
            {"world_from_target", MatrixRowsJson(world_from_target_)},
            {"chart", {{"dictionary", "DICT_4X4_1000"}, {"columns", chart_.columns}, {"rows", chart_.rows},
                       {"square_s_mm", chart_.square_s_mm}, {"square_t_mm", chart_.square_t_mm},
                       {"marker_fraction", chart_.marker_fraction}, {"black", chart_.black}, {"white", chart_.white},
                       {"layout", "square (row i from the bottom, column j from angle 0 counter-clockwise seen from above) is black when i + j is even; white squares hold markers with ids (i * columns + j) / 2; corner id = i * columns + j at angle 2 pi j / columns and height i * square_t_mm"}}},
            {"points", points}};
  }

  double CentreOfMassHeight() const override { return 0.5 * options_.height_mm; }

 private:
  CylinderTargetOptions options_;
  double radius_ = 0;
  ChartLayout chart_;
  Rigid3d world_from_target_;
};

class BoardTarget : public Subject {
 public:
  explicit BoardTarget(const BoardTargetOptions& o) : options_(o) {
    if (o.columns < 3 || o.rows < 3 || o.square_mm <= 0) throw InputError("board target: at least 3 x 3 squares");
    kind_ = CaptureKind::kCalibrationTarget;
    chart_.columns = o.columns;
    chart_.rows = o.rows;
    chart_.square_s_mm = chart_.square_t_mm = o.square_mm;
    description_ = "ChArUco board " + std::to_string(o.columns) + " x " + std::to_string(o.rows) + " squares of " +
                   std::to_string(int(o.square_mm)) + " mm";
    const double w = o.columns * o.square_mm, h = o.rows * o.square_mm, thickness = 10;
    // Box [0, w] x [0, h] x [-thickness, 0]; the chart is on the z = 0 face.
    for (int i = 0; i < 8; ++i) {
      mesh_.vertices.emplace_back((i & 1) ? w : 0.0, (i & 2) ? h : 0.0, (i & 4) ? 0.0 : -thickness);
    }
    const int quads[6][4] = {{4, 5, 7, 6}, {0, 2, 3, 1}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& q : quads) {
      mesh_.faces.push_back({q[0], q[1], q[2]});
      mesh_.faces.push_back({q[0], q[2], q[3]});
    }
    mesh_.Transform(o.world_from_board);
  }

  SurfaceReflectance Reflectance(const Eigen::Vector3d& point, int face, const Footprint& footprint) const override {
    if (face >= 2) return PlainTarget(chart_.white);  // edges and back
    const Eigen::Vector3d p = options_.world_from_board.Inverse() * point;
    const Eigen::Matrix3d r_inv = options_.world_from_board.rotation.transpose();
    return PrintedChart(chart_, p.x(), p.y(), r_inv * footprint.du, r_inv * footprint.dv, Eigen::Vector3d::UnitX(),
                        Eigen::Vector3d::UnitY());
  }

  nlohmann::json TruthJson() const override {
    nlohmann::json points = nlohmann::json::array();
    for (int i = 1; i < chart_.rows; ++i) {
      for (int j = 1; j < chart_.columns; ++j) {
        const Eigen::Vector3d p = options_.world_from_board * Eigen::Vector3d(j * options_.square_mm, i * options_.square_mm, 0);
        points.push_back(ChartPointJson(i, j, chart_.columns, p));
      }
    }
    return {{"target", "board"},
            {"world_from_board", MatrixRowsJson(options_.world_from_board)},
            {"chart", {{"dictionary", "DICT_4X4_1000"}, {"columns", chart_.columns}, {"rows", chart_.rows},
                       {"square_mm", options_.square_mm}, {"marker_fraction", chart_.marker_fraction},
                       {"black", chart_.black}, {"white", chart_.white},
                       {"layout", "square (row i along board y, column j along board x) is black when i + j is even; white squares hold markers with ids (i * columns + j) / 2; inner corner id = i * columns + j at board (j, i) * square_mm"}}},
            {"points", points}};
  }

  double CentreOfMassHeight() const override { return 0.5 * (mesh_.Max().z() + mesh_.Min().z()); }

 private:
  BoardTargetOptions options_;
  ChartLayout chart_;
};

}  // namespace

std::unique_ptr<Subject> MakeSkinSubject(TriangleMesh mesh, const SkinOptions& options, std::string description,
                                         nlohmann::json truth, int hair_label, double hair_above_z_mm) {
  return std::make_unique<SkinSubject>(std::move(mesh), options, std::move(description), std::move(truth), hair_label,
                                       hair_above_z_mm);
}

std::unique_ptr<Subject> MakeCylinderTarget(const CylinderTargetOptions& options) {
  return std::make_unique<CylinderTargetSubject>(options);
}

std::unique_ptr<Subject> MakeBoardTarget(const BoardTargetOptions& options) {
  return std::make_unique<BoardTarget>(options);
}

Rigid3d BoardPoseInFrontOf(const Rigid3d& world_from_camera, double distance_mm, int variant,
                           const BoardTargetOptions& board) {
  // Tilts (about the board's x, then y) and turns (about its normal), degrees.
  static const double kPoses[12][4] = {
      {0, 0, 0, 1.00},   {25, 0, 0, 1.00},  {-25, 0, 0, 1.00}, {0, 25, 0, 1.00},  {0, -25, 0, 1.00}, {15, 15, 20, 0.90},
      {-15, 15, -20, 0.90}, {15, -15, 35, 1.10}, {-15, -15, -35, 1.10}, {30, 10, 10, 0.95}, {-10, -30, -10, 1.05},
      {5, 5, 45, 0.85}};
  if (variant < 0 || variant >= 12) throw InputError("board pose variant " + std::to_string(variant) + " outside 0..11");
  const double* v = kPoses[variant];
  const double deg = M_PI / 180;
  // Board frame in camera coordinates: facing the camera (board +z = camera -z),
  // board x = camera x, board y = camera -y (up in the image).
  Eigen::Matrix3d facing;
  facing << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  const Eigen::Matrix3d tilt = (Eigen::AngleAxisd(v[0] * deg, Eigen::Vector3d::UnitX()) *
                                Eigen::AngleAxisd(v[1] * deg, Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(v[2] * deg, Eigen::Vector3d::UnitZ()))
                                   .toRotationMatrix();
  const Eigen::Matrix3d camera_from_board_rotation = facing * tilt;
  // The board centre on the optical axis.
  const Eigen::Vector3d centre_in_board(0.5 * board.columns * board.square_mm, 0.5 * board.rows * board.square_mm, 0);
  const Eigen::Vector3d centre_in_camera(0, 0, distance_mm * v[3]);
  const Rigid3d camera_from_board(camera_from_board_rotation, centre_in_camera - camera_from_board_rotation * centre_in_board);
  return world_from_camera * camera_from_board;
}

}  // namespace polescan
