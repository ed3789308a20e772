// The lattice of the screened Poisson solver (surface/poisson.cc): its frame
// in the world, the samples sorted along a Morton curve with their areas,
// and the levels, coarse to fine, each a sparse set of nodes in rows along x.
// Internal to the surface module.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "polescan/mesh/point_cloud.h"
#include "polescan/surface/poisson.h"

namespace polescan {

// Levels that cover the whole box have at most this many nodes; finer ones are banded.
constexpr std::size_t kWholeLevelNodes = 300000;

// Half-open runs [begin, end) of cell or node x indices along one lattice row.
struct LatticeRun {
  int begin, end;
};
using LatticeRow = std::vector<LatticeRun>;

inline void NormalizeRow(LatticeRow* row) {
  if (row->empty()) return;
  std::sort(row->begin(), row->end(), [](const LatticeRun& a, const LatticeRun& b) { return a.begin < b.begin; });
  std::size_t out = 0;
  for (std::size_t n = 1; n < row->size(); ++n) {
    if ((*row)[n].begin <= (*row)[out].end) {
      (*row)[out].end = std::max((*row)[out].end, (*row)[n].end);
    } else {
      (*row)[++out] = (*row)[n];
    }
  }
  row->resize(out + 1);
}

inline bool RowContains(const LatticeRow& row, int i) {
  auto it = std::upper_bound(row.begin(), row.end(), i, [](int v, const LatticeRun& r) { return v < r.begin; });
  return it != row.begin() && i < std::prev(it)->end;
}

enum NodeFlag : std::uint8_t {
  kFree = 1,        // solved for at this level (else fixed to the coarser level's value)
  kCellActive = 2,  // the cell whose lowest corner is this node belongs to the level
};

// The 8 corners of a cell (c = dx + 2 dy + 4 dz) from its lowest one, through the neighbour links.
inline std::array<std::int32_t, 8> CellCorners(const std::vector<std::array<std::int32_t, 6>>& nb, std::int32_t n0) {
  const std::int32_t n1 = nb[std::size_t(n0)][1], n2 = nb[std::size_t(n0)][3], n4 = nb[std::size_t(n0)][5];
  const std::int32_t n3 = nb[std::size_t(n1)][3], n5 = nb[std::size_t(n1)][5], n6 = nb[std::size_t(n2)][5];
  const std::int32_t n7 = nb[std::size_t(n3)][5];
  return {n0, n1, n2, n3, n4, n5, n6, n7};
}

// One level of the lattice: the nodes it holds, in rows along x sorted by
// (z, y, x), with f at each.
struct LatticeLevel {
  int depth = 0;
  double h = 0;              // cell edge, mm
  int shift = 0;             // finest cells per cell of this level: 2^shift
  Eigen::Vector3i cells;     // cells per axis
  std::vector<std::int32_t> row_start;  // per node row j + (ny + 1) k: first node; one extra end
  std::vector<std::int32_t> node_x;
  std::vector<std::array<std::int32_t, 6>> neighbours;  // -x +x -y +y -z +z, -1 when absent
  std::vector<std::uint8_t> flags;
  std::vector<float> value;
  double iso = 0;
  long long free_nodes = 0;

  std::size_t size() const { return node_x.size(); }
  std::int32_t Find(int i, int j, int k) const {
    if (i < 0 || j < 0 || k < 0 || i > cells.x() || j > cells.y() || k > cells.z()) return -1;
    const std::size_t row = std::size_t(j) + std::size_t(cells.y() + 1) * std::size_t(k);
    const auto first = node_x.begin() + row_start[row], last = node_x.begin() + row_start[row + 1];
    const auto it = std::lower_bound(first, last, i);
    return it != last && *it == i ? std::int32_t(it - node_x.begin()) : -1;
  }
};

// Builds a level's nodes from its cells (per cell row j + ny k).
void BuildNodes(const std::vector<LatticeRow>& cell_rows, LatticeLevel* level);

// Node n's position in finest-cell units.
Eigen::Vector3d NodePosition(const LatticeLevel& level, std::size_t n);

// f of levels[index] (or of a coarser level where that one has no cell) at u
// (finest-cell units), and its gradient in 1 / finest cells when asked.
double EvaluateField(const std::vector<LatticeLevel>& levels, int index, const Eigen::Vector3d& u,
                     Eigen::Vector3d* gradient = nullptr);

// The cloud as the solver sees it: positions in finest-cell units from the
// lattice origin, sorted along a Morton curve of their finest cells so that
// the samples of any cell of any level are contiguous.
struct LatticeSamples {
  std::vector<Eigen::Vector3d> position;   // finest-cell units
  std::vector<Eigen::Vector3f> normal;     // unit
  std::vector<float> area;                 // mm^2 each stands for
  std::vector<std::uint64_t> morton;
};

// The lattice's frame and the samples in it. The origin lies on the coarsest
// lattice and the finest lattice is the world's (node i at i * h), as marching
// tetrahedra expects.
struct PoissonLattice {
  int depth = 0, first_depth = 0;
  double h = 0;                                   // finest cell, mm
  Eigen::Matrix<long long, 3, 1> origin;          // lattice origin in finest cells from the world origin
  Eigen::Vector3i finest_cells;
  LatticeSamples samples;
};

// The frame that holds the cloud with options.scale's margin, and the samples
// sorted with their density-compensating areas.
PoissonLattice BuildLattice(const PointCloud& cloud, const SurfaceOptions& options);

// A level's cells: the whole box, or the band around the samples and the
// coarser level's surface (per cell row j + ny k).
std::vector<LatticeRow> WholeBoxRows(const LatticeLevel& level);
std::vector<LatticeRow> BandRows(const LatticeLevel& level, const PoissonLattice& lattice, const LatticeLevel& coarser,
                                 int band_cells);

}  // namespace polescan
