#include "polescan/surface/poisson.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <numeric>

#include <tbb/parallel_for.h>

#include "polescan/mesh/cell_map.h"
#include "polescan/mesh/edge_collapse.h"
#include "polescan/mesh/marching_tetrahedra.h"
#include "polescan/mesh/point_grid.h"
#include "polescan/util/error.h"

namespace polescan {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// Levels that cover the whole box have at most this many nodes; finer ones are banded.
constexpr std::size_t kWholeLevelNodes = 300000;
// Fixed block size of parallel loops and reductions: sums do not depend on the thread count.
constexpr std::size_t kBlock = 8192;

template <typename Body>
void ParallelBlocks(std::size_t n, const Body& body) {
  const std::size_t blocks = (n + kBlock - 1) / kBlock;
  tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t b) { body(b * kBlock, std::min(n, (b + 1) * kBlock)); });
}

// sum over n of term(n), in a fixed order of fixed blocks.
template <typename Term>
double DeterministicSum(std::size_t n, const Term& term) {
  const std::size_t blocks = (n + kBlock - 1) / kBlock;
  std::vector<double> partial(blocks, 0.0);
  tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t b) {
    double s = 0;
    for (std::size_t i = b * kBlock; i < std::min(n, (b + 1) * kBlock); ++i) s += term(i);
    partial[b] = s;
  });
  return std::accumulate(partial.begin(), partial.end(), 0.0);
}

// Half-open runs [begin, end) of cell or node x indices along one lattice row.
struct Interval {
  int begin, end;
};
using Row = std::vector<Interval>;

void Normalize(Row* row) {
  if (row->empty()) return;
  std::sort(row->begin(), row->end(), [](const Interval& a, const Interval& b) { return a.begin < b.begin; });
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

bool Contains(const Row& row, int i) {
  auto it = std::upper_bound(row.begin(), row.end(), i, [](int v, const Interval& r) { return v < r.begin; });
  return it != row.begin() && i < std::prev(it)->end;
}

enum NodeFlag : std::uint8_t {
  kFree = 1,        // solved for at this level (else fixed to the coarser level's value)
  kCellActive = 2,  // the cell whose lowest corner is this node belongs to the level
};

// The 8 corners of a cell (c = dx + 2 dy + 4 dz) from its lowest one, through the neighbour links.
std::array<std::int32_t, 8> CellCorners(const std::vector<std::array<std::int32_t, 6>>& nb, std::int32_t n0) {
  const std::int32_t n1 = nb[std::size_t(n0)][1], n2 = nb[std::size_t(n0)][3], n4 = nb[std::size_t(n0)][5];
  const std::int32_t n3 = nb[std::size_t(n1)][3], n5 = nb[std::size_t(n1)][5], n6 = nb[std::size_t(n2)][5];
  const std::int32_t n7 = nb[std::size_t(n3)][5];
  return {n0, n1, n2, n3, n4, n5, n6, n7};
}

// One level of the lattice: the nodes it holds, in rows along x sorted by
// (z, y, x), with f at each.
struct Level {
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
void BuildNodes(const std::vector<Row>& cell_rows, Level* level) {
  const int nx = level->cells.x(), ny = level->cells.y(), nz = level->cells.z();
  const std::size_t node_rows = std::size_t(ny + 1) * std::size_t(nz + 1);
  std::vector<Row> rows(node_rows);
  tbb::parallel_for(std::size_t(0), node_rows, [&](std::size_t r) {
    const int j = int(r % std::size_t(ny + 1)), k = int(r / std::size_t(ny + 1));
    Row& row = rows[r];
    for (int dk = -1; dk <= 0; ++dk)
      for (int dj = -1; dj <= 0; ++dj) {
        const int cj = j + dj, ck = k + dk;
        if (cj < 0 || ck < 0 || cj >= ny || ck >= nz) continue;
        for (const Interval& run : cell_rows[std::size_t(cj) + std::size_t(ny) * std::size_t(ck)]) {
          row.push_back({run.begin, run.end + 1});
        }
      }
    Normalize(&row);
  });
  level->row_start.assign(node_rows + 1, 0);
  for (std::size_t r = 0; r < node_rows; ++r) {
    int count = 0;
    for (const Interval& run : rows[r]) count += run.end - run.begin;
    level->row_start[r + 1] = level->row_start[r] + count;
  }
  const std::size_t n = std::size_t(level->row_start[node_rows]);
  level->node_x.resize(n);
  level->flags.assign(n, 0);
  tbb::parallel_for(std::size_t(0), node_rows, [&](std::size_t r) {
    const int j = int(r % std::size_t(ny + 1)), k = int(r / std::size_t(ny + 1));
    const Row* cells = j < ny && k < nz ? &cell_rows[std::size_t(j) + std::size_t(ny) * std::size_t(k)] : nullptr;
    std::size_t at = std::size_t(level->row_start[r]);
    for (const Interval& run : rows[r]) {
      for (int i = run.begin; i < run.end; ++i, ++at) {
        level->node_x[at] = i;
        if (cells && i < nx && Contains(*cells, i)) level->flags[at] |= kCellActive;
      }
    }
  });
  level->neighbours.resize(n);
  tbb::parallel_for(std::size_t(0), node_rows, [&](std::size_t r) {
    const int j = int(r % std::size_t(ny + 1)), k = int(r / std::size_t(ny + 1));
    for (std::int32_t at = level->row_start[r]; at < level->row_start[r + 1]; ++at) {
      const int i = level->node_x[std::size_t(at)];
      auto& nb = level->neighbours[std::size_t(at)];
      nb[0] = at > level->row_start[r] && level->node_x[std::size_t(at - 1)] == i - 1 ? at - 1 : -1;
      nb[1] = at + 1 < level->row_start[r + 1] && level->node_x[std::size_t(at + 1)] == i + 1 ? at + 1 : -1;
      nb[2] = level->Find(i, j - 1, k);
      nb[3] = level->Find(i, j + 1, k);
      nb[4] = level->Find(i, j, k - 1);
      nb[5] = level->Find(i, j, k + 1);
    }
  });
  // A node is solved for when every cell around it (inside the box) belongs to the level.
  tbb::parallel_for(std::size_t(0), node_rows, [&](std::size_t r) {
    const int j = int(r % std::size_t(ny + 1)), k = int(r / std::size_t(ny + 1));
    for (std::int32_t at = level->row_start[r]; at < level->row_start[r + 1]; ++at) {
      const int i = level->node_x[std::size_t(at)];
      bool free = true;
      for (int c = 0; c < 8 && free; ++c) {
        const int ci = i - (c & 1), cj = j - ((c >> 1) & 1), ck = k - ((c >> 2) & 1);
        if (ci < 0 || cj < 0 || ck < 0 || ci >= nx || cj >= ny || ck >= nz) continue;
        const std::int32_t lowest = level->Find(ci, cj, ck);
        free = lowest >= 0 && (level->flags[std::size_t(lowest)] & kCellActive);
      }
      if (free) level->flags[std::size_t(at)] |= kFree;
    }
  });
  level->free_nodes = 0;
  for (std::uint8_t f : level->flags) level->free_nodes += (f & kFree) != 0;
}

// The cloud as the solver sees it: positions in finest-cell units from the
// lattice origin, sorted along a Morton curve of their finest cells so that
// the samples of any cell of any level are contiguous.
struct Samples {
  std::vector<Eigen::Vector3d> position;   // finest-cell units
  std::vector<Eigen::Vector3f> normal;     // unit
  std::vector<float> area;                 // mm^2 each stands for
  std::vector<std::uint64_t> morton;
};

std::uint64_t SpreadBits(std::uint64_t v) {  // 21 bits to every third of 63
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}

// The screening term of one cell, M = sum_s c_s w(p_s) w(p_s)^T over its
// samples (w: the 8 trilinear weights of p_s in the cell). A cell with few
// samples keeps sqrt(c_s) w(p_s) per sample (M x costs 16 products per
// sample), one with many keeps M itself (64 products).
struct ScreenedCell {
  std::array<std::int32_t, 8> corners;
  std::int32_t offset = 0;   // into the level's screening data
  std::int32_t samples = 0;  // 0: M, 8 x 8 row by row; else this many scaled weight vectors
};
constexpr int kMaxSamplesKept = 6;

// The floor as the extraction sees it. The cut plane lies midway between two
// lattice planes: every node below it is outside (f - iso is raised to at
// least +kCutValue), and on the lattice plane just above it f - iso is raised
// to at least -kCutValue; nodes higher up keep f - iso. An edge between a
// node below with f - iso under +kCutValue and a node above with f - iso
// under -kCutValue then crosses the cut plane exactly half way.
struct FloorCut {
  long long plane_above = 0;  // world lattice index (z / cell) of the lattice plane just above the cut plane
};
// Under the soles, just above the floor, f is barely inside: on the median
// man at depth 9, 69 % of the inside nodes just above the cut plane have
// f - iso above -0.15 (-1/2 deep inside a sampled surface). With 0.05 most edges that cross the cut plane meet it half way and
// the cap is the lattice's mid-plane section (right isosceles triangles);
// larger values move the cap's vertices towards the upper nodes, into slivers
// (the median man at depth 9, 5th percentile of the cap triangles' smallest
// angle: 45 degrees with 0.05, 13 with 0.25, 3 with 1).
constexpr double kCutValue = 0.05;

class Solver {
 public:
  Solver(const PointCloud& cloud, const SurfaceOptions& options) : options_(options) {
    Eigen::AlignedBox3d box;
    for (const Eigen::Vector3f& p : cloud.positions) box.extend(p.cast<double>());
    const double extent = box.sizes().maxCoeff();
    const double margin = 0.5 * (options.scale - 1.0) * extent;
    depth_ = options.depth;
    h_ = options.scale * extent / double(1 << depth_);
    first_depth_ = std::min(depth_, 4);
    const int coarse_shift = depth_ - first_depth_;
    const double coarse_h = h_ * double(1 << coarse_shift);
    // The origin lies on the coarsest lattice and the finest lattice is the
    // world's (node i at i * h_), as marching tetrahedra expects.
    Eigen::Vector3i coarse_cells;
    for (int a = 0; a < 3; ++a) {
      const double lo = std::floor((box.min()[a] - margin) / coarse_h);
      const double hi = std::ceil((box.max()[a] + margin) / coarse_h);
      origin_[a] = (long long)lo * (1LL << coarse_shift);
      coarse_cells[a] = std::max(1, int(hi - lo));
    }
    finest_cells_ = coarse_cells * (1 << coarse_shift);
    if (finest_cells_.maxCoeff() >= (1 << 21)) throw InputError("surface: depth too large for the lattice");

    const std::size_t n = cloud.size();
    std::vector<std::uint64_t> codes(n);
    std::vector<Eigen::Vector3d> local(n);
    tbb::parallel_for(std::size_t(0), n, [&](std::size_t s) {
      local[s] = cloud.positions[s].cast<double>() / h_ - origin_.cast<double>();
      std::uint64_t code = 0;
      for (int a = 0; a < 3; ++a) {
        const std::uint64_t c = std::uint64_t(std::clamp(int(std::floor(local[s][a])), 0, finest_cells_[a] - 1));
        code |= SpreadBits(c) << a;
      }
      codes[s] = code;
    });
    std::vector<std::uint32_t> order(n);
    std::iota(order.begin(), order.end(), 0u);
    std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return codes[a] < codes[b]; });
    samples_.position.resize(n);
    samples_.normal.resize(n);
    samples_.morton.resize(n);
    tbb::parallel_for(std::size_t(0), n, [&](std::size_t s) {
      samples_.position[s] = local[order[s]];
      samples_.normal[s] = cloud.normals[order[s]].normalized();
      samples_.morton[s] = codes[order[s]];
    });
    EstimateAreas();
  }

  double cell_mm() const { return h_; }

  // Solves every level, coarse to fine.
  void Solve(std::vector<SurfaceLevel>* report) {
    for (int depth = first_depth_; depth <= depth_; ++depth) {
      const auto start = Clock::now();
      Level level;
      level.depth = depth;
      level.shift = depth_ - depth;
      level.h = h_ * double(1 << level.shift);
      level.cells = finest_cells_ / (1 << level.shift);
      const long long whole_nodes =
          (long long)(level.cells.x() + 1) * (level.cells.y() + 1) * (long long)(level.cells.z() + 1);
      const bool coarsest = levels_.empty();
      BuildNodes(coarsest || whole_nodes <= (long long)kWholeLevelNodes ? WholeBox(level) : Band(level), &level);
      level.value.assign(level.size(), 0.0f);
      if (!coarsest) {
        // Start from the coarser level's f; nodes not solved for keep it (Dirichlet).
        const int coarser = int(levels_.size()) - 1;
        ParallelBlocks(level.size(), [&](std::size_t begin, std::size_t end) {
          for (std::size_t n = begin; n < end; ++n) level.value[n] = float(Evaluate(coarser, NodePosition(level, n)));
        });
      }
      SurfaceLevel summary;
      summary.depth = depth;
      summary.cell_mm = level.h;
      summary.nodes = (long long)level.size();
      summary.free_nodes = level.free_nodes;
      SolveLevel(&level, coarsest ? std::max(500, options_.max_iterations) : options_.max_iterations,
                 coarsest ? 1e-7 : options_.tolerance, &summary);
      levels_.push_back(std::move(level));
      levels_.back().iso = IsoValue(int(levels_.size()) - 1);
      summary.seconds = SecondsSince(start);
      if (report) report->push_back(summary);
    }
  }

  double iso() const { return levels_.back().iso; }

  // Whether f < iso at some node of the finest level below world height z_mm:
  // the surface (or a piece of it) reaches below that height.
  bool ReachesBelow(double z_mm) const {
    const Level& finest = levels_.back();
    const int ny = finest.cells.y();
    for (std::size_t r = 0; r + 1 < finest.row_start.size(); ++r) {
      const long long k = (long long)(r / std::size_t(ny + 1));
      if (!(double(origin_.z() + k) * h_ < z_mm)) break;  // rows run up the lattice
      for (std::int32_t n = finest.row_start[r]; n < finest.row_start[r + 1]; ++n) {
        if (finest.value[std::size_t(n)] < finest.iso) return true;
      }
    }
    return false;
  }

  // f - iso at world points on the finest lattice (marching tetrahedra's
  // callback), with the floor's cut (FloorCut) when given.
  void FieldAtLatticePoints(const std::vector<Eigen::Vector3d>& points, std::vector<double>* values,
                            const FloorCut* cut = nullptr) const {
    values->resize(points.size());
    const Level& finest = levels_.back();
    const double iso = finest.iso;
    ParallelBlocks(points.size(), [&](std::size_t begin, std::size_t end) {
      for (std::size_t n = begin; n < end; ++n) {
        const Eigen::Vector3d u = points[n] / h_ - origin_.cast<double>();
        const int k = int(std::lround(u.z()));
        const std::int32_t node = finest.Find(int(std::lround(u.x())), int(std::lround(u.y())), k);
        const double f = node >= 0 ? double(finest.value[std::size_t(node)]) : Evaluate(int(levels_.size()) - 2, u);
        double value = f - iso;
        const long long plane = origin_.z() + k;
        if (cut && plane <= cut->plane_above) value = std::max(value, plane < cut->plane_above ? kCutValue : -kCutValue);
        (*values)[n] = value;
      }
    });
  }

  // Moves each vertex (world mm) onto f = iso by Newton steps along the
  // gradient of the trilinear f: marching tetrahedra interpolates f linearly
  // along the cube and face diagonals, where trilinear f is not linear, and
  // the edge collapse puts vertices at edge midpoints; both leave vertices off
  // the surface by up to a tenth of a cell. With a floor, the vertices on it
  // (the cap and its rim) stay, and so does a vertex that the steps would take
  // below it. Moving the rim onto f = iso within the floor plane instead folds
  // the cap where the surface meets the floor at a glancing angle (at depth 9
  // the rim would move a median 0.36 cells, a tenth of it the steps' limit of
  // 0.75, and 41 cap faces turned up).
  void ProjectOntoSurface(std::vector<Eigen::Vector3d>* vertices, std::optional<double> floor_z_mm) const {
    const double iso = levels_.back().iso;
    const int finest = int(levels_.size()) - 1;
    ParallelBlocks(vertices->size(), [&](std::size_t begin, std::size_t end) {
      for (std::size_t v = begin; v < end; ++v) {
        if (floor_z_mm && (*vertices)[v].z() == *floor_z_mm) continue;
        Eigen::Vector3d u = (*vertices)[v] / h_ - origin_.cast<double>();
        for (int step = 0; step < 3; ++step) {
          Eigen::Vector3d gradient;
          const double f = Evaluate(finest, u, &gradient) - iso;
          const double g2 = gradient.squaredNorm();
          if (!(g2 > 1e-12)) break;
          Eigen::Vector3d move = -f / g2 * gradient;
          const double length = move.norm();
          if (length > 0.25) move *= 0.25 / length;  // cells; a Newton step never jumps to another sheet
          u += move;
          if (length < 1e-4) break;
        }
        const Eigen::Vector3d projected = (u + origin_.cast<double>()) * h_;
        if (!floor_z_mm || projected.z() >= *floor_z_mm) (*vertices)[v] = projected;
      }
    });
  }

  // One world point per occupied cell four finest cells wide: every piece of
  // surface that passes by the data is found from these.
  std::vector<Eigen::Vector3d> Seeds() const {
    std::vector<Eigen::Vector3d> seeds;
    for (std::size_t s = 0; s < samples_.morton.size(); ++s) {
      if (s > 0 && samples_.morton[s] >> 6 == samples_.morton[s - 1] >> 6) continue;
      seeds.push_back((samples_.position[s] + origin_.cast<double>()) * h_);
    }
    return seeds;
  }

 private:
  // Node n's position in finest-cell units.
  Eigen::Vector3d NodePosition(const Level& level, std::size_t n) const {
    const auto row = std::upper_bound(level.row_start.begin(), level.row_start.end(), std::int32_t(n)) -
                     level.row_start.begin() - 1;
    const int j = int(row % (level.cells.y() + 1)), k = int(row / (level.cells.y() + 1));
    return Eigen::Vector3d(level.node_x[n], j, k) * double(1 << level.shift);
  }

  // f of level `index` (or of a coarser one where that level has no cell) at u
  // (finest-cell units), and its gradient in 1 / finest cells when asked.
  double Evaluate(int index, const Eigen::Vector3d& u, Eigen::Vector3d* gradient = nullptr) const {
    for (; index >= 0; --index) {
      const Level& level = levels_[std::size_t(index)];
      const Eigen::Vector3d v = u / double(1 << level.shift);
      Eigen::Vector3i c;
      for (int a = 0; a < 3; ++a) c[a] = std::clamp(int(std::floor(v[a])), 0, level.cells[a] - 1);
      const std::int32_t lowest = level.Find(c.x(), c.y(), c.z());
      if (lowest < 0 || !(level.flags[std::size_t(lowest)] & kCellActive)) continue;
      const Eigen::Vector3d t = v - c.cast<double>();
      const auto corners = CellCorners(level.neighbours, lowest);
      double f = 0;
      Eigen::Vector3d g = Eigen::Vector3d::Zero();
      for (int k = 0; k < 8; ++k) {
        const double wx = k & 1 ? t.x() : 1 - t.x(), wy = k & 2 ? t.y() : 1 - t.y(), wz = k & 4 ? t.z() : 1 - t.z();
        const double value = double(level.value[std::size_t(corners[std::size_t(k)])]);
        f += wx * wy * wz * value;
        if (gradient) {
          g += value * Eigen::Vector3d((k & 1 ? 1 : -1) * wy * wz, (k & 2 ? 1 : -1) * wx * wz, (k & 4 ? 1 : -1) * wx * wy);
        }
      }
      if (gradient) *gradient = g / double(1 << level.shift);
      return f;
    }
    throw InternalError("surface: point outside every level");
  }

  // Density-compensating areas: sample counts splatted (trilinearly) on the
  // nodes of a lattice 4 finest cells wide and read back at each sample. For a
  // plane of sigma samples per mm^2 the read-back count averages
  // (2/3) sigma h^2, hence a_s = (2/3) h^2 / count.
  void EstimateAreas() {
    const std::size_t n = samples_.position.size();
    const int shift = std::min(2, depth_ - first_depth_);
    const double scale = 1.0 / double(1 << shift), h = h_ * double(1 << shift);
    CellMap index(n / 4 + 64);
    std::vector<double> counts;
    auto corners_of = [&](const Eigen::Vector3d& u, std::array<std::int32_t, 8>* ids, std::array<double, 8>* w,
                          bool insert) {
      const Eigen::Vector3d v = u * scale;
      const Eigen::Vector3d lo = v.array().floor();
      const Eigen::Vector3d t = v - lo;
      for (int k = 0; k < 8; ++k) {
        const std::uint64_t key = PackCell(std::int64_t(lo.x()) + (k & 1), std::int64_t(lo.y()) + ((k >> 1) & 1),
                                           std::int64_t(lo.z()) + ((k >> 2) & 1));
        (*ids)[std::size_t(k)] = insert ? index.Insert(key, std::int32_t(counts.size())).first : index.Find(key);
        if (insert && (*ids)[std::size_t(k)] == std::int32_t(counts.size())) counts.push_back(0.0);
        (*w)[std::size_t(k)] = (k & 1 ? t.x() : 1 - t.x()) * (k & 2 ? t.y() : 1 - t.y()) * (k & 4 ? t.z() : 1 - t.z());
      }
    };
    std::array<std::int32_t, 8> ids;
    std::array<double, 8> w;
    for (std::size_t s = 0; s < n; ++s) {
      corners_of(samples_.position[s], &ids, &w, true);
      for (int k = 0; k < 8; ++k) counts[std::size_t(ids[std::size_t(k)])] += w[std::size_t(k)];
    }
    samples_.area.resize(n);
    ParallelBlocks(n, [&](std::size_t begin, std::size_t end) {
      std::array<std::int32_t, 8> ids_local;
      std::array<double, 8> w_local;
      for (std::size_t s = begin; s < end; ++s) {
        corners_of(samples_.position[s], &ids_local, &w_local, false);
        double density = 0;
        for (int k = 0; k < 8; ++k) density += w_local[std::size_t(k)] * counts[std::size_t(ids_local[std::size_t(k)])];
        samples_.area[s] = float((2.0 / 3.0) * h * h / std::max(density, 1e-3));
      }
    });
  }

  std::vector<Row> WholeBox(const Level& level) const {
    std::vector<Row> rows(std::size_t(level.cells.y()) * std::size_t(level.cells.z()), Row{{0, level.cells.x()}});
    return rows;
  }

  // The cells of the samples and of the coarser level's surface, grown by band_cells in every direction.
  std::vector<Row> Band(const Level& level) const {
    const int nx = level.cells.x(), ny = level.cells.y(), nz = level.cells.z();
    const std::size_t num_rows = std::size_t(ny) * std::size_t(nz);
    std::vector<std::vector<int>> seeds(num_rows);
    auto add = [&](int i, int j, int k) {
      if (i >= 0 && j >= 0 && k >= 0 && i < nx && j < ny && k < nz) {
        seeds[std::size_t(j) + std::size_t(ny) * std::size_t(k)].push_back(i);
      }
    };
    const int shift = level.shift;
    for (std::size_t s = 0; s < samples_.morton.size(); ++s) {
      if (s > 0 && samples_.morton[s] >> (3 * shift) == samples_.morton[s - 1] >> (3 * shift)) continue;
      const Eigen::Vector3d v = samples_.position[s] / double(1 << shift);
      add(int(std::floor(v.x())), int(std::floor(v.y())), int(std::floor(v.z())));
    }
    const Level& coarser = levels_.back();
    const double iso = coarser.iso;
    const int cny = coarser.cells.y();
    for (std::size_t r = 0; r + 1 < coarser.row_start.size(); ++r) {
      const int j = int(r % std::size_t(cny + 1)), k = int(r / std::size_t(cny + 1));
      for (std::int32_t n = coarser.row_start[r]; n < coarser.row_start[r + 1]; ++n) {
        if (!(coarser.flags[std::size_t(n)] & kCellActive)) continue;
        bool below = false, above = false;
        for (std::int32_t corner : CellCorners(coarser.neighbours, n)) {
          (coarser.value[std::size_t(corner)] < iso ? below : above) = true;
        }
        if (!(below && above)) continue;
        const int i = coarser.node_x[std::size_t(n)];
        for (int child = 0; child < 8; ++child) add(2 * i + (child & 1), 2 * j + ((child >> 1) & 1), 2 * k + ((child >> 2) & 1));
      }
    }
    const int b = options_.band_cells;
    std::vector<Row> rows(num_rows);
    tbb::parallel_for(std::size_t(0), num_rows, [&](std::size_t r) {
      std::vector<int>& xs = seeds[r];
      std::sort(xs.begin(), xs.end());
      for (int x : xs) rows[r].push_back({std::max(0, x - b), std::min(nx, x + b + 1)});
      Normalize(&rows[r]);
    });
    // Grow along y, then along z: the union of the rows within b.
    for (int axis = 1; axis <= 2; ++axis) {
      std::vector<Row> grown(num_rows);
      tbb::parallel_for(std::size_t(0), num_rows, [&](std::size_t r) {
        const int j = int(r % std::size_t(ny)), k = int(r / std::size_t(ny));
        for (int d = -b; d <= b; ++d) {
          const int jj = axis == 1 ? j + d : j, kk = axis == 2 ? k + d : k;
          if (jj < 0 || kk < 0 || jj >= ny || kk >= nz) continue;
          const Row& source = rows[std::size_t(jj) + std::size_t(ny) * std::size_t(kk)];
          grown[r].insert(grown[r].end(), source.begin(), source.end());
        }
        Normalize(&grown[r]);
      });
      rows = std::move(grown);
    }
    return rows;
  }

  // Splats the samples onto the level: edge targets t (per node, the edge to
  // +x, +y, +z) and the screening matrices of the cells holding samples.
  void Splat(const Level& level, std::vector<std::array<float, 3>>* targets, std::vector<ScreenedCell>* cells,
             std::vector<float>* screening_data) const {
    targets->assign(level.size(), {0.0f, 0.0f, 0.0f});
    cells->clear();
    screening_data->clear();
    const double scale = 1.0 / double(1 << level.shift);
    const double inv_h2 = 1.0 / (level.h * level.h);
    const double screening = options_.point_weight * inv_h2;  // alpha / h with alpha = point_weight / h
    const int shift3 = 3 * level.shift;
    std::array<std::int32_t, 27> block{};  // nodes (c - 1 .. c + 1)^3 around the sample's cell c
    Eigen::Vector3i cell(-1, -1, -1);
    std::vector<std::array<double, 8>> weights;  // sqrt(c_s) w(p_s) of the cell's samples
    auto flush = [&] {
      if (cell.x() < 0) return;
      ScreenedCell screened;
      for (int k = 0; k < 8; ++k) {
        screened.corners[std::size_t(k)] = block[std::size_t((1 + (k & 1)) + 3 * (1 + ((k >> 1) & 1)) + 9 * (1 + ((k >> 2) & 1)))];
      }
      if (!std::all_of(screened.corners.begin(), screened.corners.end(), [](std::int32_t c) { return c >= 0; })) return;
      screened.offset = std::int32_t(screening_data->size());
      if (weights.size() <= std::size_t(kMaxSamplesKept)) {
        screened.samples = std::int32_t(weights.size());
        for (const auto& w : weights)
          for (double v : w) screening_data->push_back(float(v));
      } else {
        for (int a = 0; a < 8; ++a)
          for (int b = 0; b < 8; ++b) {
            double m = 0;
            for (const auto& w : weights) m += w[std::size_t(a)] * w[std::size_t(b)];
            screening_data->push_back(float(m));
          }
      }
      cells->push_back(screened);
    };
    for (std::size_t s = 0; s < samples_.position.size(); ++s) {
      const Eigen::Vector3d v = samples_.position[s] * scale;
      if (s == 0 || samples_.morton[s] >> shift3 != samples_.morton[s - 1] >> shift3) {
        flush();
        for (int a = 0; a < 3; ++a) cell[a] = std::clamp(int(std::floor(v[a])), 0, level.cells[a] - 1);
        for (int dk = -1; dk <= 1; ++dk)
          for (int dj = -1; dj <= 1; ++dj) {
            std::int32_t at = level.Find(cell.x() - 1, cell.y() + dj, cell.z() + dk);
            for (int di = -1; di <= 1; ++di) {
              const std::size_t slot = std::size_t((di + 1) + 3 * (dj + 1) + 9 * (dk + 1));
              if (di > -1) {
                at = at >= 0 ? level.neighbours[std::size_t(at)][1]
                             : level.Find(cell.x() + di, cell.y() + dj, cell.z() + dk);
              }
              block[slot] = at;
            }
          }
        weights.clear();
      }
      const Eigen::Vector3d t = v - cell.cast<double>();
      const double area = samples_.area[s];
      // Screening: the cell's trilinear weights.
      const double root_c = std::sqrt(screening * area);
      std::array<double, 8> w;
      for (int k = 0; k < 8; ++k) {
        w[std::size_t(k)] = root_c * (k & 1 ? t.x() : 1 - t.x()) * (k & 2 ? t.y() : 1 - t.y()) * (k & 4 ? t.z() : 1 - t.z());
      }
      weights.push_back(w);
      // Edge targets: the normal spread along each axis by a box two cells
      // wide around the sample (t of an edge: the box's overlap with it, so
      // that f at the nodes is the box's running integral, linear across the
      // two nodes around the sample), and linearly across the other axes.
      const Eigen::Vector3f& normal = samples_.normal[s];
      for (int axis = 0; axis < 3; ++axis) {
        const double amount = area * double(normal[axis]) * inv_h2;
        const int b1 = (axis + 1) % 3, b2 = (axis + 2) % 3;
        const double along[3] = {0.5 * (1 - t[axis]), 0.5, 0.5 * t[axis]};
        for (int e = 0; e < 3; ++e)
          for (int k = 0; k < 4; ++k) {
            int offset[3];
            offset[axis] = e - 1;
            offset[b1] = k & 1;
            offset[b2] = (k >> 1) & 1;
            const double weight = along[e] * (k & 1 ? t[b1] : 1 - t[b1]) * (k & 2 ? t[b2] : 1 - t[b2]);
            const std::int32_t node = block[std::size_t((offset[0] + 1) + 3 * (offset[1] + 1) + 9 * (offset[2] + 1))];
            if (node >= 0) (*targets)[std::size_t(node)][std::size_t(axis)] += float(amount * weight);
          }
      }
    }
    flush();
  }

  void SolveLevel(Level* level, int max_iterations, double tolerance, SurfaceLevel* summary) const {
    std::vector<std::array<float, 3>> targets;
    std::vector<ScreenedCell> cells;
    std::vector<float> screening;
    Splat(*level, &targets, &cells, &screening);
    const std::size_t n = level->size();
    const auto& nb = level->neighbours;
    const auto& flags = level->flags;
    // Cells of one parity share no node, so each colour scatters in parallel without races.
    std::array<std::vector<std::int32_t>, 8> colours;
    for (std::size_t c = 0; c < cells.size(); ++c) {
      const int i = level->node_x[std::size_t(cells[c].corners[0])];
      const Eigen::Vector3d p = NodePosition(*level, std::size_t(cells[c].corners[0])) / double(1 << level->shift);
      const int colour = (i & 1) | ((int(std::lround(p.y())) & 1) << 1) | ((int(std::lround(p.z())) & 1) << 2);
      colours[std::size_t(colour)].push_back(std::int32_t(c));
    }
    // Divergence of the targets; diagonal of the matrix.
    std::vector<float> rhs(n, 0.0f), diagonal(n, 0.0f);
    ParallelBlocks(n, [&](std::size_t begin, std::size_t end) {
      for (std::size_t i = begin; i < end; ++i) {
        if (!(flags[i] & kFree)) continue;
        double b = 0;
        int degree = 0;
        for (int axis = 0; axis < 3; ++axis) {
          const std::int32_t below = nb[i][std::size_t(2 * axis)], above = nb[i][std::size_t(2 * axis + 1)];
          if (below >= 0) b += targets[std::size_t(below)][std::size_t(axis)];
          if (above >= 0) b -= targets[i][std::size_t(axis)];
          degree += (below >= 0) + (above >= 0);
        }
        rhs[i] = float(b);
        diagonal[i] = float(degree);
      }
    });
    for (const ScreenedCell& cell : cells) {
      const float* data = screening.data() + cell.offset;
      for (int k = 0; k < 8; ++k) {
        const std::size_t node = std::size_t(cell.corners[std::size_t(k)]);
        if (!(flags[node] & kFree)) continue;
        if (cell.samples == 0) {
          diagonal[node] += data[9 * k];
        } else {
          for (int s = 0; s < cell.samples; ++s) diagonal[node] += data[8 * s + k] * data[8 * s + k];
        }
      }
    }
    // y = A x on the free nodes (0 elsewhere), using x at every node.
    auto apply = [&](const std::vector<float>& x, std::vector<float>* y) {
      ParallelBlocks(n, [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) {
          if (!(flags[i] & kFree)) {
            (*y)[i] = 0;
            continue;
          }
          float sum = 0;
          for (int d = 0; d < 6; ++d) {
            const std::int32_t j = nb[i][std::size_t(d)];
            if (j >= 0) sum += x[i] - x[std::size_t(j)];
          }
          (*y)[i] = sum;
        }
      });
      for (const auto& colour : colours) {
        ParallelBlocks(colour.size(), [&](std::size_t begin, std::size_t end) {
          for (std::size_t c = begin; c < end; ++c) {
            const ScreenedCell& cell = cells[std::size_t(colour[c])];
            const float* data = screening.data() + cell.offset;
            float xs[8], sum[8] = {0, 0, 0, 0, 0, 0, 0, 0};
            for (int k = 0; k < 8; ++k) xs[k] = x[std::size_t(cell.corners[std::size_t(k)])];
            if (cell.samples == 0) {
              for (int a = 0; a < 8; ++a)
                for (int b = 0; b < 8; ++b) sum[a] += data[8 * a + b] * xs[b];
            } else {
              for (int s = 0; s < cell.samples; ++s) {
                const float* w = data + 8 * s;
                float v = 0;
                for (int k = 0; k < 8; ++k) v += w[k] * xs[k];
                for (int k = 0; k < 8; ++k) sum[k] += w[k] * v;
              }
            }
            for (int k = 0; k < 8; ++k) {
              const std::size_t node = std::size_t(cell.corners[std::size_t(k)]);
              if (flags[node] & kFree) (*y)[node] += sum[k];
            }
          }
        });
      }
    };
    std::vector<float>& x = level->value;
    std::vector<float> r(n), z(n), p(n, 0.0f), q(n);
    apply(x, &q);
    ParallelBlocks(n, [&](std::size_t begin, std::size_t end) {
      for (std::size_t i = begin; i < end; ++i) {
        r[i] = (flags[i] & kFree) ? rhs[i] - q[i] : 0.0f;
        z[i] = (flags[i] & kFree) ? r[i] / diagonal[i] : 0.0f;
        p[i] = z[i];
      }
    });
    const double rhs_norm = std::sqrt(DeterministicSum(n, [&](std::size_t i) { return double(rhs[i]) * rhs[i]; }));
    double rz = DeterministicSum(n, [&](std::size_t i) { return double(r[i]) * z[i]; });
    double residual = std::sqrt(DeterministicSum(n, [&](std::size_t i) { return double(r[i]) * r[i]; }));
    int iteration = 0;
    while (iteration < max_iterations && residual > tolerance * rhs_norm && rz > 0) {
      apply(p, &q);
      const double pq = DeterministicSum(n, [&](std::size_t i) { return double(p[i]) * q[i]; });
      if (!(pq > 0)) break;
      const float alpha = float(rz / pq);
      ParallelBlocks(n, [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) {
          if (!(flags[i] & kFree)) continue;
          x[i] += alpha * p[i];
          r[i] -= alpha * q[i];
          z[i] = r[i] / diagonal[i];
        }
      });
      const double rz_next = DeterministicSum(n, [&](std::size_t i) { return double(r[i]) * z[i]; });
      residual = std::sqrt(DeterministicSum(n, [&](std::size_t i) { return double(r[i]) * r[i]; }));
      const float beta = float(rz_next / rz);
      rz = rz_next;
      ParallelBlocks(n, [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) p[i] = z[i] + beta * p[i];
      });
      ++iteration;
    }
    summary->iterations = iteration;
    summary->relative_residual = rhs_norm > 0 ? residual / rhs_norm : 0.0;
  }

  // The area-weighted mean of f at the samples.
  double IsoValue(int index) const {
    const std::size_t n = samples_.position.size();
    const double weighted = DeterministicSum(n, [&](std::size_t s) {
      return double(samples_.area[s]) * Evaluate(index, samples_.position[s]);
    });
    const double total = DeterministicSum(n, [&](std::size_t s) { return double(samples_.area[s]); });
    return weighted / total;
  }

  const SurfaceOptions& options_;
  int depth_ = 0, first_depth_ = 0;
  double h_ = 0;                     // finest cell, mm
  Eigen::Matrix<long long, 3, 1> origin_;  // lattice origin in finest cells from the world origin
  Eigen::Vector3i finest_cells_;
  Samples samples_;
  std::vector<Level> levels_;
};

// Per vertex: within distance_mm of some sample.
std::vector<char> NearSamples(const TriangleMesh& mesh, const PointCloud& cloud, double distance_mm) {
  const PointGrid grid(cloud.positions, distance_mm);
  std::vector<char> near(mesh.vertices.size());
  ParallelBlocks(near.size(), [&](std::size_t begin, std::size_t end) {
    for (std::size_t v = begin; v < end; ++v) near[v] = grid.NearestDistance(mesh.vertices[v], distance_mm) <= distance_mm;
  });
  return near;
}

// Lowers the cap onto the floor: the faces of marching tetrahedra whose three
// vertices lie on lattice edges that cross the cut plane (below the next
// lattice plane up, upper_plane_mm; every vertex lies at or above the cut).
// Such a face comes from a tetrahedron whose upper corners are all inside
// and lower ones all outside, where the field falls strictly along every
// vertical line (in a Kuhn tetrahedron d/dz of the linear interpolant is the
// difference of one upper and one lower corner value): it faces down and
// stays so when lowered, with no fold.
void LowerCapOntoFloor(TriangleMesh* mesh, double upper_plane_mm, double floor_z_mm, double tolerance_mm) {
  auto crosses = [&](int v) { return mesh->vertices[std::size_t(v)].z() < upper_plane_mm - tolerance_mm; };
  std::vector<char> lower(mesh->vertices.size(), 0);
  for (const auto& face : mesh->faces) {
    if (!(crosses(face[0]) && crosses(face[1]) && crosses(face[2]))) continue;
    for (int v : face) lower[std::size_t(v)] = 1;
  }
  for (std::size_t v = 0; v < lower.size(); ++v) {
    if (lower[v]) mesh->vertices[v].z() = floor_z_mm;
  }
}

// A face of the floor cap: its three vertices exactly on the floor.
bool OnFloor(const TriangleMesh& mesh, const std::array<int, 3>& face, double floor_z_mm) {
  for (int v : face) {
    if (mesh.vertices[std::size_t(v)].z() != floor_z_mm) return false;
  }
  return true;
}

// Area, volume, the far and bridged shares (near: per vertex, within the far
// distance of a sample), the floor contact and the lowest vertex.
void ReportAreas(const TriangleMesh& mesh, const std::vector<char>& near, std::optional<double> floor_z_mm,
                 SurfaceReport* out) {
  double far_area = 0, far_floor_area = 0;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const auto& face = mesh.faces[std::size_t(f)];
    const bool on_floor = floor_z_mm && OnFloor(mesh, face, *floor_z_mm);
    const double area = mesh.FaceArea(f);
    if (on_floor) out->floor_contact_mm2 += area;
    if (near[std::size_t(face[0])] && near[std::size_t(face[1])] && near[std::size_t(face[2])]) continue;
    far_area += area;
    if (on_floor) far_floor_area += area;
  }
  out->area_mm2 = mesh.SurfaceArea();
  out->volume_mm3 = mesh.SignedVolume();
  out->far_area_fraction = out->area_mm2 > 0 ? far_area / out->area_mm2 : 0.0;
  out->bridged_area_fraction = out->area_mm2 > 0 ? (far_area - far_floor_area) / out->area_mm2 : 0.0;
  out->lowest_z_mm = mesh.Min().z();
}

}  // namespace

bool SurfaceOptions::Check(std::string* why) const {
  auto fail = [&](const char* text) {
    if (why) *why = text;
    return false;
  };
  if (depth < 4 || depth > 13) return fail("depth must be in [4, 13]");
  if (!(scale >= 1.05 && scale <= 4)) return fail("scale must be in [1.05, 4]");
  if (!(point_weight >= 0 && point_weight <= 100)) return fail("point_weight must be in [0, 100]");
  if (band_cells < 2 || band_cells > 8) return fail("band_cells must be in [2, 8]");
  if (max_iterations < 1 || max_iterations > 10000) return fail("max_iterations must be in [1, 10000]");
  if (!(tolerance > 0 && tolerance < 1)) return fail("tolerance must be in (0, 1)");
  if (!(far_distance_mm >= 0)) return fail("far_distance_mm must be >= 0");
  if (!(collapse_fraction >= 0 && collapse_fraction < 0.5)) return fail("collapse_fraction must be in [0, 0.5)");
  if (!std::isfinite(floor_z_mm)) return fail("floor_z_mm must be finite");
  return true;
}

void CheckOrientedCloud(const PointCloud& cloud, const std::string& source) {
  const std::string why = cloud.Validate();
  if (!why.empty()) throw InputError::At(source, "vertex", why);
  if (cloud.empty()) throw InputError::At(source, "vertex", "the cloud is empty: no surface to reconstruct");
  if (cloud.normals.empty()) {
    throw InputError::At(source, "vertex", "no normals (nx ny nz): Poisson reconstruction needs oriented points");
  }
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!cloud.normals[i].allFinite() || !(cloud.normals[i].squaredNorm() > 1e-12f)) {
      throw InputError::At(source, "vertex " + std::to_string(i), "normal is zero or not finite");
    }
  }
  Eigen::AlignedBox3f box;
  for (const Eigen::Vector3f& p : cloud.positions) box.extend(p);
  if (!(box.sizes().maxCoeff() > 1e-3f)) {
    throw InputError::At(source, "vertex", "every point lies at the same place: the cloud has no extent");
  }
}

TriangleMesh ReconstructSurface(const PointCloud& cloud, const SurfaceOptions& options, SurfaceReport* report) {
  const auto start = Clock::now();
  std::string why;
  if (!options.Check(&why)) throw InputError("surface options: " + why);
  CheckOrientedCloud(cloud, "point cloud");
  SurfaceReport local;
  SurfaceReport& out = report ? *report : local;
  out = SurfaceReport();
  out.points = (long long)cloud.size();

  Solver solver(cloud, options);
  out.cell_mm = solver.cell_mm();
  out.setup_seconds = SecondsSince(start);
  const auto solve_start = Clock::now();
  solver.Solve(&out.levels);
  out.iso_value = solver.iso();
  out.solve_seconds = SecondsSince(solve_start);

  const auto extract_start = Clock::now();
  // The cut plane: the first plane midway between two lattice planes at or above the floor.
  FloorCut cut;
  cut.plane_above = (long long)std::ceil(options.floor_z_mm / solver.cell_mm() - 0.5) + 1;
  const double cut_z_mm = (double(cut.plane_above) - 0.5) * solver.cell_mm();
  out.floor_z_mm = options.floor_z_mm;
  out.floor_cut = options.cut_at_floor && solver.ReachesBelow(cut_z_mm);
  MarchingOptions marching;
  marching.spacing_mm = solver.cell_mm();
  Eigen::AlignedBox3d bounds;
  for (const Eigen::Vector3f& p : cloud.positions) bounds.extend(p.cast<double>());
  TriangleMesh mesh = MarchTetrahedra(
      [&](const std::vector<Eigen::Vector3d>& points, std::vector<double>* values) {
        solver.FieldAtLatticePoints(points, values, out.floor_cut ? &cut : nullptr);
      },
      bounds, marching, nullptr, solver.Seeds());
  if (out.floor_cut) {
    LowerCapOntoFloor(&mesh, double(cut.plane_above) * solver.cell_mm(), options.floor_z_mm, 1e-4 * solver.cell_mm());
  }
  if (options.collapse_fraction > 0) CollapseShortEdges(&mesh, options.collapse_fraction * solver.cell_mm());
  if (options.project_vertices) {
    solver.ProjectOntoSurface(&mesh.vertices, out.floor_cut ? std::optional<double>(options.floor_z_mm) : std::nullopt);
  }
  const MeshTopology topology = AnalyzeTopology(mesh);
  if (mesh.faces.empty() || !topology.IsClosedManifold()) {
    throw InternalError("surface: the reconstructed mesh is not a closed 2-manifold: " + topology.Describe());
  }
  out.extract_seconds = SecondsSince(extract_start);

  out.far_distance_mm = options.far_distance_mm > 0 ? options.far_distance_mm : 3 * solver.cell_mm();
  out.vertices = mesh.num_vertices();
  out.faces = mesh.num_faces();
  out.components = topology.components;
  ReportAreas(mesh, NearSamples(mesh, cloud, out.far_distance_mm),
              out.floor_cut ? std::optional<double>(options.floor_z_mm) : std::nullopt, &out);
  out.total_seconds = SecondsSince(start);
  return mesh;
}

TriangleMesh TrimFarSurface(const TriangleMesh& closed, const PointCloud& cloud, double distance_mm,
                            std::optional<double> floor_z_mm) {
  Require(distance_mm > 0, "surface: the trimming distance must be > 0");
  const std::vector<char> near = NearSamples(closed, cloud, distance_mm);
  TriangleMesh trimmed;
  std::vector<int> index(closed.vertices.size(), -1);
  for (const auto& face : closed.faces) {
    const bool measured = near[std::size_t(face[0])] && near[std::size_t(face[1])] && near[std::size_t(face[2])];
    if (!measured && !(floor_z_mm && OnFloor(closed, face, *floor_z_mm))) continue;
    std::array<int, 3> kept;
    for (int k = 0; k < 3; ++k) {
      int& id = index[std::size_t(face[std::size_t(k)])];
      if (id < 0) {
        id = trimmed.num_vertices();
        trimmed.vertices.push_back(closed.vertices[std::size_t(face[std::size_t(k)])]);
      }
      kept[std::size_t(k)] = id;
    }
    trimmed.faces.push_back(kept);
  }
  return trimmed;
}

}  // namespace polescan
