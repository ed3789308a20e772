#include "polescan/fit/fit_model.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "polescan/fit/fit_landmarks.h"
#include "polescan/mesh/closest_point.h"
#include "polescan/mesh/point_grid.h"
#include "polescan/util/error.h"
#include "polescan/util/timer.h"

namespace polescan {
namespace {

using Positions = std::vector<Eigen::Vector3d>;

std::vector<std::vector<int>> Neighbours(const TriangleMesh& mesh) {
  std::vector<std::set<int>> sets(mesh.vertices.size());
  for (const auto& f : mesh.faces) {
    for (int k = 0; k < 3; ++k) {
      sets[std::size_t(f[std::size_t(k)])].insert(f[std::size_t((k + 1) % 3)]);
      sets[std::size_t(f[std::size_t((k + 1) % 3)])].insert(f[std::size_t(k)]);
    }
  }
  std::vector<std::vector<int>> out(sets.size());
  for (std::size_t v = 0; v < sets.size(); ++v) out[v].assign(sets[v].begin(), sets[v].end());
  return out;
}

// Per vertex, per region: the region's share, 1 inside it, blended over a few
// rings across its boundaries (diffusion of the indicator on the mesh graph).
Eigen::MatrixXd RegionWeights(const TriangleMesh& mesh, const std::vector<std::vector<int>>& neighbours,
                              int iterations) {
  const int n = mesh.num_vertices();
  Eigen::MatrixXd w = Eigen::MatrixXd::Zero(n, kNumBodyParts);
  for (int v = 0; v < n; ++v) w(v, mesh.vertex_labels[std::size_t(v)]) = 1;
  for (int it = 0; it < iterations; ++it) {
    Eigen::MatrixXd next(n, kNumBodyParts);
    for (int v = 0; v < n; ++v) {
      Eigen::RowVectorXd sum = w.row(v);
      for (int u : neighbours[std::size_t(v)]) sum += w.row(u);
      next.row(v) = sum / double(neighbours[std::size_t(v)].size() + 1);
    }
    w.swap(next);
  }
  return w;
}

Positions VertexNormals(const TriangleMesh& shape, const Positions& x) {
  TriangleMesh m;
  m.vertices = x;
  m.faces = shape.faces;
  return m.VertexNormals();
}

struct Scan {
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3d> normals;
  // Points on the rim of the data (next to a hole or the edge of what the
  // rig saw): never a target, or the rim would drag the bridge over a hole
  // (the crown of the head, the soles) down onto itself.
  std::vector<char> rim;
};

// A point is on the rim when its neighbours within `radius` lie off to one
// side: their mean offset along the tangent plane exceeds a third of the radius.
void MarkRim(Scan* scan, double radius) {
  const PointGrid grid(scan->positions, radius);
  scan->rim.assign(scan->positions.size(), 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, scan->positions.size(), 1024),
                    [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      const Eigen::Vector3d p = scan->positions[i].cast<double>();
      const Eigen::Vector3d& n = scan->normals[i];
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      int count = 0;
      grid.ForEachNear(scan->positions[i], radius, [&](int j) {
        const Eigen::Vector3d d = scan->positions[std::size_t(j)].cast<double>() - p;
        if (d.squaredNorm() > radius * radius) return;
        sum += d - d.dot(n) * n;
        ++count;
      });
      scan->rim[i] = count < 4 || (sum / count).norm() > radius / 3 ? 1 : 0;
    }
  });
}

Scan Subsample(const PointCloud& cloud, int samples) {
  Scan scan;
  const std::size_t stride = std::max<std::size_t>(1, (cloud.size() + std::size_t(samples) - 1) / std::size_t(samples));
  for (std::size_t i = 0; i < cloud.size(); i += stride) {
    scan.positions.push_back(cloud.positions[i]);
    scan.normals.push_back(cloud.normals[i].cast<double>().normalized());
  }
  return scan;
}

// A data term on one vertex: where it should be, and how much that counts.
struct Pull {
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  double weight = 0;
  double distance = 0;  // to the closest scan point
};

// Template to scan: each vertex to its closest scan point within `radius`
// whose normal is within the angle; the target is that point, or (tangent)
// the vertex's projection onto the point's tangent plane.
std::vector<Pull> ForwardPulls(const Positions& x, const Positions& normals, const Scan& scan, const PointGrid& grid,
                               double radius, double min_cos, bool tangent) {
  std::vector<Pull> pulls(x.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, x.size(), 512), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t v = r.begin(); v != r.end(); ++v) {
      double distance = 0;
      const int i = grid.Nearest(x[v], radius, &distance);
      if (i < 0 || scan.rim[std::size_t(i)]) continue;
      const Eigen::Vector3d& n = scan.normals[std::size_t(i)];
      if (n.dot(normals[v]) < min_cos) continue;
      const Eigen::Vector3d c = scan.positions[std::size_t(i)].cast<double>();
      pulls[v].target = tangent ? Eigen::Vector3d(x[v] - (x[v] - c).dot(n) * n) : c;
      pulls[v].weight = 1;
      pulls[v].distance = distance;
    }
  });
  return pulls;
}

// Scan to template: each scan point (every `stride`-th) pulls its closest
// vertex within `radius` with a compatible normal; a vertex's target is the
// mean of the points that chose it.
std::vector<Pull> ReversePulls(const Positions& x, const Positions& normals, const Scan& scan, double radius,
                               double min_cos, int stride) {
  std::vector<Eigen::Vector3f> xf(x.size());
  for (std::size_t v = 0; v < x.size(); ++v) xf[v] = x[v].cast<float>();
  const PointGrid vertex_grid(xf, std::max(10.0, radius / 4));
  std::vector<Pull> pulls(x.size());
  for (std::size_t i = 0; i < scan.positions.size(); i += std::size_t(stride)) {
    if (scan.rim[i]) continue;
    const Eigen::Vector3d p = scan.positions[i].cast<double>();
    const int v = vertex_grid.Nearest(p, radius);
    if (v < 0 || scan.normals[i].dot(normals[std::size_t(v)]) < min_cos) continue;
    pulls[std::size_t(v)].target += p;
    pulls[std::size_t(v)].weight += 1;
  }
  for (Pull& pull : pulls) {
    if (pull.weight > 0) pull.target /= pull.weight;
  }
  return pulls;
}

// The shape space: per region an affine map P_r (3 x 4) of the placed
// template, x_v = sum_r w_vr P_r [x0_v; 1]. Least squares on the pulls plus
// the agreement of neighbouring regions' maps on the vertices where both
// have weight, and a weak pull towards the identity.
Positions ApplyRegionMaps(const Positions& x0, const Eigen::MatrixXd& w, const std::vector<Eigen::Matrix<double, 3, 4>>& maps) {
  Positions x(x0.size());
  for (std::size_t v = 0; v < x0.size(); ++v) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    const Eigen::Vector4d h(x0[v].x(), x0[v].y(), x0[v].z(), 1);
    for (int r = 0; r < kNumBodyParts; ++r) {
      if (w(int(v), r) > 0) sum += w(int(v), r) * (maps[std::size_t(r)] * h);
    }
    x[v] = sum;
  }
  return x;
}

std::vector<Eigen::Matrix<double, 3, 4>> SolveRegionMaps(const Positions& x0, const Eigen::MatrixXd& w,
                                                         const std::vector<Pull>& pulls, double smoothness,
                                                         const std::vector<std::pair<int, int>>& adjacent, double alike,
                                                         const Eigen::Vector3d& scale_centre) {
  const int unknowns = 4 * kNumBodyParts;
  Eigen::MatrixXd normal = Eigen::MatrixXd::Zero(unknowns, unknowns);
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(unknowns, 3);
  for (std::size_t v = 0; v < x0.size(); ++v) {
    const Eigen::Vector4d h(x0[v].x() - scale_centre.x(), x0[v].y() - scale_centre.y(), x0[v].z() - scale_centre.z(), 1);
    Eigen::VectorXd row = Eigen::VectorXd::Zero(unknowns);
    for (int r = 0; r < kNumBodyParts; ++r) row.segment<4>(4 * r) = w(int(v), r) * h;
    if (pulls[v].weight > 0) {
      normal += pulls[v].weight * row * row.transpose();
      rhs += pulls[v].weight * row * (pulls[v].target - scale_centre).transpose();
    }
    // Agreement: where two regions share a vertex, their maps should agree there.
    for (int r = 0; r < kNumBodyParts; ++r) {
      for (int s = r + 1; s < kNumBodyParts; ++s) {
        const double both = std::min(w(int(v), r), w(int(v), s));
        if (both < 0.05) continue;
        Eigen::VectorXd d = Eigen::VectorXd::Zero(unknowns);
        d.segment<4>(4 * r) = h;
        d.segment<4>(4 * s) = -h;
        normal += smoothness * both * d * d.transpose();
      }
    }
  }
  // Neighbouring regions alike: a region the scan sees only in part (the head
  // without its crown, a hand) takes its scale and turn from its neighbours.
  const double scale_sq = std::max(1.0, normal.trace() / unknowns);
  for (const auto& [r, s] : adjacent) {
    for (int k = 0; k < 3; ++k) {
      normal(4 * r + k, 4 * r + k) += alike * scale_sq;
      normal(4 * s + k, 4 * s + k) += alike * scale_sq;
      normal(4 * r + k, 4 * s + k) -= alike * scale_sq;
      normal(4 * s + k, 4 * r + k) -= alike * scale_sq;
    }
  }
  // A weak pull towards the identity keeps regions without data in place.
  const double prior = 1e-3 * scale_sq;
  for (int r = 0; r < kNumBodyParts; ++r) {
    for (int k = 0; k < 4; ++k) normal(4 * r + k, 4 * r + k) += prior;
    for (int c = 0; c < 3; ++c) rhs(4 * r + c, c) += prior;  // identity: row c of P is e_c
  }
  const Eigen::MatrixXd solution = normal.ldlt().solve(rhs);
  std::vector<Eigen::Matrix<double, 3, 4>> maps(kNumBodyParts);
  for (int r = 0; r < kNumBodyParts; ++r) {
    // P_r maps centred coordinates; fold the centre back in.
    Eigen::Matrix<double, 3, 4> centred;
    for (int k = 0; k < 4; ++k) centred.col(k) = solution.row(4 * r + k).transpose();
    const Eigen::Matrix3d a = centred.leftCols<3>();
    maps[std::size_t(r)].leftCols<3>() = a;
    maps[std::size_t(r)].col(3) = centred.col(3) + scale_centre - a * scale_centre;
  }
  return maps;
}

// The uniform Laplacian: (L x)_v = x_v - mean of its neighbours.
Eigen::SparseMatrix<double> Laplacian(const std::vector<std::vector<int>>& neighbours) {
  std::vector<Eigen::Triplet<double>> t;
  for (std::size_t v = 0; v < neighbours.size(); ++v) {
    t.emplace_back(int(v), int(v), 1.0);
    for (int u : neighbours[v]) t.emplace_back(int(v), u, -1.0 / double(neighbours[v].size()));
  }
  Eigen::SparseMatrix<double> l(int(neighbours.size()), int(neighbours.size()));
  l.setFromTriplets(t.begin(), t.end());
  return l;
}

}  // namespace

void FitOptions::Check() const {
  auto fail = [](const std::string& field, const std::string& why) { throw InputError("fit: " + field + ": " + why); };
  if (scan_samples < 1000) fail("scan_samples", "must be at least 1000");
  if (stature_passes < 0) fail("stature_passes", "must be at least 0");
  if (stature_iterations < 1) fail("stature_iterations", "must be at least 1");
  if (shape_iterations < 1) fail("shape_iterations", "must be at least 1");
  if (!(shape_start_mm >= shape_end_mm && shape_end_mm > 0)) fail("shape_start_mm", "must be >= shape_end_mm > 0");
  if (!(shape_smoothness >= 0)) fail("shape_smoothness", "must be >= 0");
  if (!(shape_alike >= 0)) fail("shape_alike", "must be >= 0");
  if (stiffness.empty()) fail("stiffness", "needs at least one round");
  for (double s : stiffness) {
    if (!(s > 0)) fail("stiffness", "every value must be > 0");
  }
  if (rounds_per_stiffness < 1) fail("rounds_per_stiffness", "must be at least 1");
  if (!(max_distance_mm > 0)) fail("max_distance_mm", "must be > 0");
  if (!(max_normal_angle_deg > 0 && max_normal_angle_deg <= 180)) fail("max_normal_angle_deg", "must be in (0, 180]");
  if (!(support_mm > 0)) fail("support_mm", "must be > 0");
  if (!(rim_mm > 0)) fail("rim_mm", "must be > 0");
}

FitResult FitTemplate(const BodyTemplate& body_template, const PointCloud& cloud, const FitOptions& options,
                      const std::string& what) {
  options.Check();
  if (cloud.normals.size() != cloud.size()) throw InputError(what + ": the cloud has no normals (nx, ny, nz)");
  FitResult result;
  result.frame = FindScanFrame(cloud, what);
  const Stopwatch stopwatch;
  const TriangleMesh& t = body_template.mesh;
  const int n = t.num_vertices();
  const auto neighbours = Neighbours(t);
  const Eigen::MatrixXd weights = RegionWeights(t, neighbours, 6);
  Scan scan = Subsample(cloud, options.scan_samples);
  MarkRim(&scan, options.rim_mm);
  const double min_cos = std::cos(options.max_normal_angle_deg * M_PI / 180.0);

  // 1. Place the template on the scan's frame: turn to its facing, scale to its stature.
  double template_top = -1e300;
  Eigen::Vector2d template_centre = Eigen::Vector2d::Zero();
  int trunk = 0;
  for (const Eigen::Vector3d& p : t.vertices) template_top = std::max(template_top, p.z());
  for (const Eigen::Vector3d& p : t.vertices) {
    if (p.z() >= 0.6 * template_top && p.z() < 0.7 * template_top) template_centre += p.head<2>(), ++trunk;
  }
  template_centre /= std::max(trunk, 1);
  Eigen::Matrix3d turn;
  turn.col(0) = result.frame.forward;
  turn.col(1) = result.frame.left;
  turn.col(2) = Eigen::Vector3d::UnitZ();
  const auto place = [&](double stature_mm) {
    const double scale = stature_mm / template_top;
    Positions placed(static_cast<std::size_t>(n));
    for (int v = 0; v < n; ++v) {
      const Eigen::Vector3d& p = t.vertices[std::size_t(v)];
      const Eigen::Vector3d local(p.x() - template_centre.x(), p.y() - template_centre.y(), p.z());
      placed[std::size_t(v)] = turn * (scale * local) + result.frame.trunk_centre;
    }
    return placed;
  };

  // 2. Shape space: affine maps per region, closest points both ways, shrinking radii.
  std::vector<std::pair<int, int>> adjacent;
  for (int c = 0; c < kNumFeatureCurves; ++c) {
    const CurveRegions r = FeatureCurveRegions()[std::size_t(c)];
    if (r.first != r.second) adjacent.emplace_back(r.first, r.second);
  }
  const PointGrid coarse_grid(scan.positions, 20.0);
  const Eigen::Vector3d centre = result.frame.trunk_centre + Eigen::Vector3d(0, 0, 0.55 * result.frame.stature_mm);
  const auto shape_fit = [&](const Positions& x0, int iterations) {
    Positions x = x0;
    for (int it = 0; it < iterations; ++it) {
      const double f = iterations == 1 ? 1.0 : double(it) / double(iterations - 1);
      const double radius = options.shape_start_mm * std::pow(options.shape_end_mm / options.shape_start_mm, f);
      const Positions normals = VertexNormals(t, x);
      std::vector<Pull> pulls = ForwardPulls(x, normals, scan, coarse_grid, radius, min_cos, false);
      const std::vector<Pull> reverse = ReversePulls(x, normals, scan, radius, min_cos, 4);
      for (int v = 0; v < n; ++v) {
        const Pull& r = reverse[std::size_t(v)];
        if (r.weight <= 0) continue;
        Pull& p = pulls[std::size_t(v)];
        // Equal say for both directions.
        p.target = p.weight > 0 ? 0.5 * (p.target + r.target) : r.target;
        p.weight = 1;
      }
      const auto maps = SolveRegionMaps(x0, weights, pulls, options.shape_smoothness, adjacent, options.shape_alike, centre);
      x = ApplyRegionMaps(x0, weights, maps);
    }
    return x;
  };
  // The cloud's top is not the vertex where the crown is unseen (the paper's
  // rig misses its top 45-90 mm), and a template placed that much too small
  // keeps its landmarks slid down its limbs and trunk after the shape fit (a
  // cylinder fits as well anywhere along its axis). So short shape fits first
  // estimate the stature (the head completed from its sides), and the
  // template is placed again at each estimate.
  result.stature_estimate_mm = result.frame.stature_mm;
  for (int pass = 0; pass < options.stature_passes; ++pass) {
    double top = -1e300;
    for (const Eigen::Vector3d& p : shape_fit(place(result.stature_estimate_mm), options.stature_iterations)) {
      top = std::max(top, p.z());
    }
    result.stature_estimate_mm = std::max(top, result.frame.stature_mm);
  }
  Positions x = shape_fit(place(result.stature_estimate_mm), options.shape_iterations);
  result.shape_seconds = stopwatch.Seconds();

  // 3. Non-rigid: data on the tangent planes, Laplacian stiffness relative to the shape fit.
  const Positions shaped = x;
  const Eigen::SparseMatrix<double> l = Laplacian(neighbours);
  const Eigen::SparseMatrix<double> ltl = Eigen::SparseMatrix<double>(l.transpose()) * l;
  Eigen::MatrixXd shaped_m(n, 3);
  for (int v = 0; v < n; ++v) shaped_m.row(v) = shaped[std::size_t(v)].transpose();
  const Eigen::MatrixXd detail = ltl * shaped_m;
  const PointGrid fine_grid(scan.positions, 5.0);
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver;
  bool analysed = false;
  std::vector<Pull> pulls;
  for (double stiffness : options.stiffness) {
    for (int round = 0; round < options.rounds_per_stiffness; ++round) {
      const Positions normals = VertexNormals(t, x);
      pulls = ForwardPulls(x, normals, scan, fine_grid, options.max_distance_mm, min_cos, true);
      Eigen::SparseMatrix<double> a = stiffness * ltl;
      Eigen::MatrixXd b = stiffness * detail;
      for (int v = 0; v < n; ++v) {
        const Pull& p = pulls[std::size_t(v)];
        a.coeffRef(v, v) += p.weight;
        b.row(v) += p.weight * p.target.transpose();
      }
      if (!analysed) {
        solver.analyzePattern(a);
        analysed = true;
      }
      solver.factorize(a);
      if (solver.info() != Eigen::Success) throw InternalError("fit: the non-rigid system is singular");
      const Eigen::MatrixXd solution = solver.solve(b);
      for (int v = 0; v < n; ++v) x[std::size_t(v)] = solution.row(v).transpose();
    }
  }
  // The final closest points decide support and residuals.
  const Positions normals = VertexNormals(t, x);
  pulls = ForwardPulls(x, normals, scan, fine_grid, options.max_distance_mm, min_cos, false);
  result.nonrigid_seconds = stopwatch.Seconds() - result.shape_seconds;

  result.mesh = t;
  result.mesh.vertices = x;
  result.mesh.vertex_support.assign(std::size_t(n), 0);
  result.regions.resize(kNumBodyParts);
  std::vector<double> sum(kNumBodyParts, 0);
  for (int v = 0; v < n; ++v) {
    const int region = t.vertex_labels[std::size_t(v)];
    RegionResidual& r = result.regions[std::size_t(region)];
    ++r.vertices;
    const Pull& p = pulls[std::size_t(v)];
    if (p.weight > 0 && p.distance <= options.support_mm) {
      result.mesh.vertex_support[std::size_t(v)] = 1;
      ++r.supported;
      sum[std::size_t(region)] += p.distance * p.distance;
    }
  }
  for (int r = 0; r < kNumBodyParts; ++r) {
    result.regions[std::size_t(r)].region = BodyPartNames()[std::size_t(r)];
    const int s = result.regions[std::size_t(r)].supported;
    result.regions[std::size_t(r)].rms_mm = s > 0 ? std::sqrt(sum[std::size_t(r)] / s) : 0;
  }
  result.landmarks = FitLandmarks(body_template, shaped, result.mesh, turn, result.frame.trunk_centre);
  return result;
}

}  // namespace polescan
