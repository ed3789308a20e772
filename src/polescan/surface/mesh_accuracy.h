// How close a reconstructed surface lies to the true one, both ways, over the
// area the cloud captured (holes in the data are not counted against the
// reconstruction, and a bridge over them is not credited either).
//
//   const SurfaceAccuracy a = CompareWithTruth(mesh, ReadPly("truth/S1/subject.ply"), cloud, {});
//   // a.mesh_to_truth.mean_mm: mesh vertices to the true surface
//   // a.truth_to_mesh.p99_mm: true-surface samples to the mesh
#pragma once

#include <cstdint>

#include "polescan/mesh/point_cloud.h"
#include "polescan/mesh/triangle_mesh.h"

namespace polescan {

struct AccuracyOptions {
  // The captured area: the part of either surface within this of a cloud sample, mm.
  double captured_mm = 3.0;
  // Area-uniform samples of the true surface (before keeping the captured ones).
  long long truth_samples = 400000;
  // Distances are capped here (a piece of surface missing altogether counts as this far), mm.
  double max_distance_mm = 50.0;
  std::uint64_t seed = 7;
};

struct DistanceStatistics {
  long long count = 0;
  double mean_mm = 0, p99_mm = 0, max_mm = 0;
};

struct SurfaceAccuracy {
  DistanceStatistics mesh_to_truth;   // captured mesh vertices to the true surface
  DistanceStatistics truth_to_mesh;   // captured true-surface samples to the mesh
  double captured_fraction = 0;       // of the true-surface samples
};

SurfaceAccuracy CompareWithTruth(const TriangleMesh& mesh, const TriangleMesh& truth, const PointCloud& cloud,
                                 const AccuracyOptions& options = {});

}  // namespace polescan
