#include "polescan/body/body_generator.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "polescan/body/body_landmarks.h"
#include "polescan/body/body_shape.h"
#include "polescan/mesh/edge_collapse.h"
#include "polescan/mesh/marching_tetrahedra.h"
#include "polescan/measure/landmarks.h"
#include "polescan/util/error.h"
#include "polescan/util/logging.h"
#include "polescan/util/timer.h"
#include "polescan/measure/landmarks_json.h"

namespace polescan {
namespace {

// Zone radii around their centres, mm: a hand's breadth under the chin, about
// the armpit's hollow, the crotch and the inner thighs beside it.
// The zones' radii are those of measure/landmarks.h, which finds the same zones on any body.
constexpr double kSubmentalRadius = kSubmentalRadiusMm;
constexpr double kAxillaryRadius = kAxillaryRadiusMm;
constexpr double kGroinRadius = kGroinRadiusMm;
static_assert(kLandmarkZoneSubmental == kZoneSubmental && kLandmarkZoneAxillary == kZoneAxillary &&
              kLandmarkZoneGroin == kZoneGroin);

bool BoxNearZ(const Eigen::Vector3d& lower, const Eigen::Vector3d& upper, double z, double margin) {
  return lower.z() <= z + margin && upper.z() >= z - margin;
}

double DistanceToBox(const Eigen::Vector3d& p, const Eigen::Vector3d& lower, const Eigen::Vector3d& upper) {
  return (p.cwiseMax(lower).cwiseMin(upper) - p).norm();
}

// The cells the measurements look at: slabs around the horizontal measuring
// planes, the top of the head, a column under the crotch, and the tilted neck
// plane near the neck. A margin of two cells on each side keeps every triangle
// that crosses a plane.
CellFilter MeasurementRegions(const Landmarks& landmarks, double grid) {
  const double margin = 2 * grid;
  const double chest_z =
      0.5 * (landmarks.at(kLandmarkChestPointLeft).z() + landmarks.at(kLandmarkChestPointRight).z());
  const std::vector<double> levels = {chest_z, landmarks.at(kLandmarkOmphalion).z(),
                                      landmarks.at(kLandmarkButtockPoint).z(),
                                      landmarks.at(kLandmarkGlutealFurrowRight).z()};
  const double top = landmarks.at("vertex").z();
  const Eigen::Vector3d crotch = landmarks.at(kLandmarkCrotch);
  const Plane neck = NeckGirthPlane(landmarks);
  const Eigen::Vector3d neck_centre =
      0.5 * (landmarks.at(kLandmarkNeckFront) + landmarks.at(kLandmarkNeckBack));
  return [=](const Eigen::Vector3d& lower, const Eigen::Vector3d& upper) {
    for (double z : levels) {
      if (BoxNearZ(lower, upper, z, margin)) return true;
    }
    if (upper.z() >= top - 3 * grid) return true;
    if (lower.x() <= crotch.x() + margin && upper.x() >= crotch.x() - margin && lower.y() <= crotch.y() + margin &&
        upper.y() >= crotch.y() - margin && lower.z() <= crotch.z() + margin) {
      return true;
    }
    const Eigen::Vector3d centre = 0.5 * (lower + upper);
    const double half_diagonal = 0.5 * (upper - lower).norm();
    if (std::abs(neck.SignedDistance(centre)) <= half_diagonal + margin &&
        DistanceToBox(neck_centre, lower, upper) <= 200) {
      return true;
    }
    return false;
  };
}

BatchField FieldOf(const BodyShape& shape) {
  return [&shape](const std::vector<Eigen::Vector3d>& points, std::vector<double>* values) {
    shape.EvaluateMany(points, values);
  };
}

// The fitting loop works on a vector u of the controls in millimetres of the
// measurement each one mainly drives (a girth scale s as target x ln s, the
// acromia's half spacing doubled), so that d measurement / d u is close to the
// identity, and updates a Jacobian estimate by Broyden's rule as it goes: the
// trunk bottom also moves the thigh's measuring level, the thigh size the
// crotch, the buttocks the hip and thigh girths.
constexpr int kNumControls = 9;
using ControlVector = Eigen::Matrix<double, kNumControls, 1>;
using ControlMatrix = Eigen::Matrix<double, kNumControls, kNumControls>;

const char* const kControlKeys[kNumControls] = {kStature,   kChestGirth,   kWaistGirth, kHipGirth,       kNeckGirth,
                                                kThighGirth, kCrotchHeight, kArmLength, kShoulderBreadth};

ControlVector ToVector(const ShapeControls& c, const std::map<std::string, double>& target) {
  ControlVector u;
  u << c.head_top_z, target.at(kChestGirth) * std::log(c.chest_scale), target.at(kWaistGirth) * std::log(c.waist_scale),
      target.at(kHipGirth) * std::log(c.hip_scale), target.at(kNeckGirth) * std::log(c.neck_scale),
      target.at(kThighGirth) * std::log(c.thigh_scale), c.crotch_z, target.at(kArmLength) * std::log(c.arm_scale),
      2 * c.acromion_half_breadth;
  return u;
}

ShapeControls FromVector(const ControlVector& u, const std::map<std::string, double>& target) {
  ShapeControls c;
  c.head_top_z = u(0);
  c.chest_scale = std::exp(u(1) / target.at(kChestGirth));
  c.waist_scale = std::exp(u(2) / target.at(kWaistGirth));
  c.hip_scale = std::exp(u(3) / target.at(kHipGirth));
  c.neck_scale = std::exp(u(4) / target.at(kNeckGirth));
  c.thigh_scale = std::exp(u(5) / target.at(kThighGirth));
  c.crotch_z = u(6);
  c.arm_scale = std::exp(u(7) / target.at(kArmLength));
  c.acromion_half_breadth = 0.5 * u(8);
  return c;
}

ControlVector Residual(const std::map<std::string, double>& measured, const std::map<std::string, double>& target) {
  ControlVector r;
  for (int i = 0; i < kNumControls; ++i) r(i) = measured.at(kControlKeys[i]) - target.at(kControlKeys[i]);
  return r;
}

// Solves a x = b by Gaussian elimination with partial pivoting, in a fixed
// order of operations. False when a is singular.
bool Solve(ControlMatrix a, ControlVector b, ControlVector* x) {
  for (int col = 0; col < kNumControls; ++col) {
    int pivot = col;
    for (int row = col + 1; row < kNumControls; ++row) {
      if (std::abs(a(row, col)) > std::abs(a(pivot, col))) pivot = row;
    }
    if (!(std::abs(a(pivot, col)) > 1e-9)) return false;
    a.row(col).swap(a.row(pivot));
    std::swap(b(col), b(pivot));
    for (int row = col + 1; row < kNumControls; ++row) {
      const double factor = a(row, col) / a(col, col);
      for (int k = col; k < kNumControls; ++k) a(row, k) -= factor * a(col, k);
      b(row) -= factor * b(col);
    }
  }
  for (int row = kNumControls - 1; row >= 0; --row) {
    double s = b(row);
    for (int k = row + 1; k < kNumControls; ++k) s -= a(row, k) * (*x)(k);
    (*x)(row) = s / a(row, row);
  }
  return true;
}

double MaxAbs(const std::map<std::string, double>& deviation) {
  double worst = 0;
  for (const auto& [key, value] : deviation) worst = std::max(worst, std::abs(value));
  return worst;
}

}  // namespace

void GenerateBodyOptions::Check() const {
  if (!(grid_mm >= 1 && grid_mm <= 20)) throw InputError::At("", "grid_mm", "must be in [1, 20] mm");
  if (!(tolerance_mm > 0 && tolerance_mm <= 50)) throw InputError::At("", "tolerance_mm", "must be in (0, 50] mm");
  if (max_iterations < 1 || max_iterations > 100) throw InputError::At("", "max_iterations", "must be in [1, 100]");
  if (!(collapse_fraction >= 0 && collapse_fraction <= 0.6)) {
    throw InputError::At("", "collapse_fraction", "must be in [0, 0.6]");
  }
}

double GeneratedBody::MaxAbsDeviation() const { return MaxAbs(deviation_mm); }

GeneratedBody GenerateBody(const BodyParameters& parameters, const GenerateBodyOptions& options) {
  parameters.Check();
  options.Check();
  const std::map<std::string, double> targets = parameters.Targets();
  MarchingOptions marching;
  marching.spacing_mm = options.grid_mm;

  GeneratedBody body;
  body.id = parameters.id;
  body.sex = parameters.sex;
  body.parameters = parameters;
  body.targets_mm = targets;
  body.grid_mm = options.grid_mm;
  body.tolerance_mm = options.tolerance_mm;

  ShapeControls controls = BodyShape::InitialControls(parameters);
  ShapeControls best = controls;
  double best_error = std::numeric_limits<double>::infinity();
  ControlMatrix jacobian = ControlMatrix::Identity();
  ControlVector u = ToVector(controls, targets), previous_u = u, previous_r = ControlVector::Zero();
  for (int iteration = 1; iteration <= options.max_iterations; ++iteration) {
    const Stopwatch stopwatch;
    controls = FromVector(u, targets);
    const BodyShape shape(parameters, controls);
    const Landmarks landmarks = FindBodyLandmarks(shape);
    // Seeds: the measuring landmarks, on the surface inside their regions.
    std::vector<Eigen::Vector3d> seeds;
    for (const char* name : {"vertex", kLandmarkChestPointLeft, kLandmarkChestPointRight, kLandmarkOmphalion,
                             kLandmarkButtockPoint, kLandmarkGlutealFurrowRight, kLandmarkNeckFront, kLandmarkNeckBack,
                             kLandmarkCrotch}) {
      seeds.push_back(landmarks.at(name));
    }
    const TriangleMesh slabs = MarchTetrahedra(FieldOf(shape), shape.Bounds(), marching,
                                               MeasurementRegions(landmarks, options.grid_mm), seeds);
    const BodyMeasurements measured = MeasureBody(slabs, landmarks, TargetKeys());
    const ControlVector r = Residual(measured.values_mm, targets);
    body.iterations = iteration;
    const double error = r.cwiseAbs().maxCoeff();
    if (spdlog::should_log(spdlog::level::debug)) {
      std::string line;
      for (int i = 0; i < kNumControls; ++i) line += fmt::format(" {} {:+.2f}", kControlKeys[i], r(i));
      spdlog::debug("{} iteration {} ({:.3f} s): {} faces in the measuring regions;{}", parameters.id, iteration,
                    stopwatch.Seconds(), slabs.num_faces(), line);
    }
    if (error < best_error) {
      best_error = error;
      best = controls;
    }
    if (error <= options.tolerance_mm) break;
    if (iteration > 1) {
      // Broyden's update from the last step, when the step was large enough for
      // the change to stand above the lattice's jitter (hundredths of a mm).
      const ControlVector du = u - previous_u, dr = r - previous_r;
      if (du.norm() > 0.05) jacobian += ((dr - jacobian * du) * du.transpose()) / du.squaredNorm();
    }
    ControlVector step;
    if (!Solve(jacobian, -r, &step)) {
      jacobian = ControlMatrix::Identity();
      step = -r;
    }
    // Never more than 60 mm (or 6 % of a girth) at once.
    const double largest = step.cwiseAbs().maxCoeff();
    if (largest > 60) step *= 60 / largest;
    previous_u = u;
    previous_r = r;
    u += step;
  }

  // The whole surface of the best controls, measured once more on the full mesh.
  Stopwatch stopwatch;
  const BodyShape shape(parameters, best);
  body.landmarks = FindBodyLandmarks(shape);
  body.mesh = MarchTetrahedra(FieldOf(shape), shape.Bounds(), marching, nullptr, shape.SurfaceSeeds());
  spdlog::debug("{}: full mesh {:.3f} s, {} faces", parameters.id, stopwatch.Seconds(), body.mesh.num_faces());
  if (options.collapse_fraction > 0) {
    stopwatch.Restart();
    // Where the measurements look the mesh stays exactly as measured while fitting.
    const CellFilter regions = MeasurementRegions(body.landmarks, options.grid_mm);
    const EdgeCollapseSummary collapse = CollapseShortEdges(
        &body.mesh, options.collapse_fraction * options.grid_mm, 2,
        [&regions](const Eigen::Vector3d& p) { return regions(p, p); });
    spdlog::debug("{}: {} short edges collapsed in {:.3f} s, {} faces", parameters.id, collapse.collapsed,
                  stopwatch.Seconds(), body.mesh.num_faces());
  }
  stopwatch.Restart();
  const BodyMeasurements measured = MeasureBody(body.mesh, body.landmarks, BodyMeasurementKeys(parameters.sex));
  spdlog::debug("{}: measured in {:.3f} s", parameters.id, stopwatch.Seconds());
  body.measured_mm = measured.values_mm;
  for (const auto& [key, value] : targets) body.deviation_mm[key] = body.measured_mm.at(key) - value;
  body.converged = body.MaxAbsDeviation() <= options.tolerance_mm;

  // Labels and zones per vertex.
  stopwatch.Restart();
  const std::size_t n = body.mesh.vertices.size();
  body.mesh.vertex_labels.assign(n, 0);
  body.zones.assign(n, 0);
  const Eigen::Vector3d submental = body.landmarks.at("submental");
  const Eigen::Vector3d axilla_left = body.landmarks.at("axilla_left"), axilla_right = body.landmarks.at("axilla_right");
  const Eigen::Vector3d crotch = body.landmarks.at(kLandmarkCrotch);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      const Eigen::Vector3d& v = body.mesh.vertices[i];
      body.mesh.vertex_labels[i] = shape.PartAt(v);
      std::uint8_t zone = 0;
      if ((v - submental).norm() < kSubmentalRadius) zone |= kZoneSubmental;
      if ((v - axilla_left).norm() < kAxillaryRadius || (v - axilla_right).norm() < kAxillaryRadius) {
        zone |= kZoneAxillary;
      }
      if ((v - crotch).norm() < kGroinRadius) zone |= kZoneGroin;
      body.zones[i] = zone;
    }
  });
  spdlog::debug("{}: labels and zones {:.3f} s", parameters.id, stopwatch.Seconds());
  return body;
}

nlohmann::json GeneratedBody::ToTruthJson() const {
  nlohmann::json out;
  out["format_name"] = "polescan-body-truth";
  out["format_version"] = "1.0.0";
  out["id"] = id;
  out["sex"] = ToString(sex);
  out["measurements_mm"] = measured_mm;
  out["targets_mm"] = targets_mm;
  out["deviation_mm"] = deviation_mm;
  out["max_abs_deviation_mm"] = MaxAbsDeviation();
  out["dimensions_mm"] = parameters.dimensions_mm;
  out["arm_abduction_deg"] = parameters.arm_abduction_deg;
  out["leg_spread_deg"] = parameters.leg_spread_deg;
  out["landmarks_mm"] = LandmarksToJson(landmarks);
  out["fit"] = {{"iterations", iterations}, {"converged", converged}, {"tolerance_mm", tolerance_mm},
                {"grid_mm", grid_mm}};
  const MeshTopology topology = AnalyzeTopology(mesh);
  out["mesh"] = {{"num_vertices", mesh.num_vertices()}, {"num_faces", mesh.num_faces()},
                 {"closed_manifold", topology.IsClosedManifold()}, {"components", topology.components},
                 {"surface_area_mm2", mesh.SurfaceArea()}, {"volume_mm3", mesh.SignedVolume()}};
  std::vector<int> part_vertices(kNumBodyParts, 0);
  for (int label : mesh.vertex_labels) ++part_vertices[std::size_t(label)];
  nlohmann::json parts = nlohmann::json::array();
  for (int p = 0; p < kNumBodyParts; ++p) {
    parts.push_back({{"id", p}, {"name", BodyPartNames()[std::size_t(p)]}, {"vertices", part_vertices[std::size_t(p)]}});
  }
  out["parts"] = parts;
  int counts[3] = {0, 0, 0};
  for (std::uint8_t z : zones) {
    for (int b = 0; b < 3; ++b) counts[b] += (z >> b) & 1;
  }
  out["zones"] = {{"submental", {{"bit", int(kZoneSubmental)}, {"vertices", counts[0]}}},
                  {"axillary", {{"bit", int(kZoneAxillary)}, {"vertices", counts[1]}}},
                  {"groin", {{"bit", int(kZoneGroin)}, {"vertices", counts[2]}}}};
  return out;
}

const std::vector<std::string>& BodyPartNames() {
  static const std::vector<std::string> names = {
      "head",       "neck",        "torso",        "upper_arm_left", "upper_arm_right", "forearm_left",
      "forearm_right", "hand_left", "hand_right",  "thigh_left",     "thigh_right",     "shank_left",
      "shank_right", "foot_left",   "foot_right"};
  return names;
}

BodyPart BodyPartFromName(const std::string& name) {
  const auto& names = BodyPartNames();
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return BodyPart(i);
  }
  throw InputError("body part: unknown name \"" + name + "\"");
}

}  // namespace polescan
