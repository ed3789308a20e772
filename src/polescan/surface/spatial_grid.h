// Uniform cubic cells for proximity queries: the nearest sample of a cloud
// (trimming, the captured area) and the nearest point of a triangle mesh
// (accuracy against a true surface).
//
//   const NearestPointGrid samples(cloud.positions, 4.0);
//   const bool near = samples.Nearest(vertex, 4.0) <= 4.0;
//   const TriangleGrid truth(true_mesh, 4.0);
//   const double d = truth.Distance(point, 20.0);   // mm, capped at 20
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "polescan/mesh/triangle_mesh.h"

namespace polescan {

// uint64 cell key -> int32, open addressing. Lookups do not depend on the
// order of insertion, so everything built on it is deterministic.
class CellMap {
 public:
  explicit CellMap(std::size_t expected = 1024);
  // The value stored for key, inserting `value` when absent.
  std::int32_t Insert(std::uint64_t key, std::int32_t value);
  std::int32_t Find(std::uint64_t key) const;  // -1 when absent
  std::size_t size() const { return size_; }

 private:
  std::size_t Slot(std::uint64_t key) const;
  void Grow();
  std::vector<std::uint64_t> keys_;
  std::vector<std::int32_t> values_;
  std::size_t mask_ = 0, size_ = 0;
};

// 21 bits per axis, offset so that negative cells work (+-1e6 cells).
std::uint64_t PackCell(std::int64_t i, std::int64_t j, std::int64_t k);

class NearestPointGrid {
 public:
  NearestPointGrid(const std::vector<Eigen::Vector3f>& points, double cell_mm);
  // Distance to the nearest point, searching the cells within `reach_mm`
  // (at most a few cells); +infinity when none is within reach_mm.
  double Nearest(const Eigen::Vector3d& query, double reach_mm) const;

 private:
  double cell_;
  CellMap cells_;
  std::vector<std::int32_t> begin_;           // per occupied cell: first index into sorted_ (and a final end)
  std::vector<Eigen::Vector3f> sorted_;       // the points, grouped by cell
};

class TriangleGrid {
 public:
  TriangleGrid(const TriangleMesh& mesh, double cell_mm);
  // Distance from `query` to the mesh surface, or max_mm when it is farther.
  double Distance(const Eigen::Vector3d& query, double max_mm) const;

 private:
  const TriangleMesh& mesh_;
  double cell_;
  CellMap cells_;
  std::vector<std::int32_t> begin_;
  std::vector<std::int32_t> faces_;           // face indices grouped by cell (a face in every cell its box touches)
};

// Distance from p to the triangle (a, b, c), by the region of the closest point.
double PointTriangleDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                             const Eigen::Vector3d& c);

}  // namespace polescan
