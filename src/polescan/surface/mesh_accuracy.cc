#include "polescan/surface/mesh_accuracy.h"

#include <algorithm>

#include <tbb/parallel_for.h>

#include "polescan/mesh/closest_point.h"
#include "polescan/mesh/point_grid.h"
#include "polescan/surface/sample_cloud.h"
#include "polescan/util/error.h"
#include "polescan/util/statistics.h"

namespace polescan {
namespace {

// Distances from the captured points to `target`.
DistanceStatistics Distances(const std::vector<Eigen::Vector3d>& points, const TriangleMesh& target,
                             const PointGrid& cloud, const AccuracyOptions& options) {
  const ClosestPointGrid grid(target, 4.0);
  std::vector<double> distance(points.size(), -1.0);
  tbb::parallel_for(std::size_t(0), points.size(), [&](std::size_t n) {
    if (cloud.NearestDistance(points[n], options.captured_mm) <= options.captured_mm) {
      distance[n] = grid.Distance(points[n], options.max_distance_mm);
    }
  });
  distance.erase(std::remove(distance.begin(), distance.end(), -1.0), distance.end());
  DistanceStatistics s;
  s.count = (long long)distance.size();
  if (distance.empty()) return s;
  s.mean_mm = Mean(distance);
  s.p99_mm = Percentile(distance, 0.99);
  s.max_mm = *std::max_element(distance.begin(), distance.end());
  return s;
}

}  // namespace

SurfaceAccuracy CompareWithTruth(const TriangleMesh& mesh, const TriangleMesh& truth, const PointCloud& cloud,
                                 const AccuracyOptions& options) {
  Require(options.captured_mm > 0 && options.max_distance_mm > 0 && options.truth_samples > 0,
          "accuracy: captured_mm, max_distance_mm and truth_samples must be > 0");
  Require(!mesh.faces.empty() && !truth.faces.empty() && !cloud.empty(),
          "accuracy: the mesh, the truth and the cloud must not be empty");
  const PointGrid near(cloud.positions, options.captured_mm);
  SurfaceAccuracy a;
  a.mesh_to_truth = Distances(mesh.vertices, truth, near, options);
  CloudSampling sampling;
  sampling.points = options.truth_samples;
  sampling.noise_mm = 0;
  sampling.seed = options.seed;
  const PointCloud samples = SampleOrientedCloud(truth, sampling);
  std::vector<Eigen::Vector3d> points(samples.size());
  for (std::size_t n = 0; n < samples.size(); ++n) points[n] = samples.positions[n].cast<double>();
  a.truth_to_mesh = Distances(points, mesh, near, options);
  a.captured_fraction = double(a.truth_to_mesh.count) / double(samples.size());
  return a;
}

}  // namespace polescan
