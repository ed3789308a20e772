#include "polescan/surface/internal/poisson_lattice.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <tbb/parallel_for.h>

#include "polescan/mesh/cell_map.h"
#include "polescan/surface/internal/deterministic_blocks.h"
#include "polescan/util/error.h"

namespace polescan {
namespace {

std::uint64_t SpreadBits(std::uint64_t v) {  // 21 bits to every third of 63
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}

// Density-compensating areas: sample counts splatted (trilinearly) on the
// nodes of a lattice 4 finest cells wide and read back at each sample. For a
// plane of sigma samples per mm^2 the read-back count averages
// (2/3) sigma h^2, hence a_s = (2/3) h^2 / count.
void EstimateAreas(PoissonLattice* out) {
  PoissonLattice& lattice = *out;
  const std::size_t n = lattice.samples.position.size();
  const int shift = std::min(2, lattice.depth - lattice.first_depth);
  const double scale = 1.0 / double(1 << shift), h = lattice.h * double(1 << shift);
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
    corners_of(lattice.samples.position[s], &ids, &w, true);
    for (int k = 0; k < 8; ++k) counts[std::size_t(ids[std::size_t(k)])] += w[std::size_t(k)];
  }
  lattice.samples.area.resize(n);
  ParallelBlocks(n, [&](std::size_t begin, std::size_t end) {
    std::array<std::int32_t, 8> ids_local;
    std::array<double, 8> w_local;
    for (std::size_t s = begin; s < end; ++s) {
      corners_of(lattice.samples.position[s], &ids_local, &w_local, false);
      double density = 0;
      for (int k = 0; k < 8; ++k) density += w_local[std::size_t(k)] * counts[std::size_t(ids_local[std::size_t(k)])];
      lattice.samples.area[s] = float((2.0 / 3.0) * h * h / std::max(density, 1e-3));
    }
  });
}

}  // namespace

void BuildNodes(const std::vector<LatticeRow>& cell_rows, LatticeLevel* level) {
  const int nx = level->cells.x(), ny = level->cells.y(), nz = level->cells.z();
  const std::size_t node_rows = std::size_t(ny + 1) * std::size_t(nz + 1);
  std::vector<LatticeRow> rows(node_rows);
  tbb::parallel_for(std::size_t(0), node_rows, [&](std::size_t r) {
    const int j = int(r % std::size_t(ny + 1)), k = int(r / std::size_t(ny + 1));
    LatticeRow& row = rows[r];
    for (int dk = -1; dk <= 0; ++dk)
      for (int dj = -1; dj <= 0; ++dj) {
        const int cj = j + dj, ck = k + dk;
        if (cj < 0 || ck < 0 || cj >= ny || ck >= nz) continue;
        for (const LatticeRun& run : cell_rows[std::size_t(cj) + std::size_t(ny) * std::size_t(ck)]) {
          row.push_back({run.begin, run.end + 1});
        }
      }
    NormalizeRow(&row);
  });
  level->row_start.assign(node_rows + 1, 0);
  for (std::size_t r = 0; r < node_rows; ++r) {
    int count = 0;
    for (const LatticeRun& run : rows[r]) count += run.end - run.begin;
    level->row_start[r + 1] = level->row_start[r] + count;
  }
  const std::size_t n = std::size_t(level->row_start[node_rows]);
  level->node_x.resize(n);
  level->flags.assign(n, 0);
  tbb::parallel_for(std::size_t(0), node_rows, [&](std::size_t r) {
    const int j = int(r % std::size_t(ny + 1)), k = int(r / std::size_t(ny + 1));
    const LatticeRow* cells = j < ny && k < nz ? &cell_rows[std::size_t(j) + std::size_t(ny) * std::size_t(k)] : nullptr;
    std::size_t at = std::size_t(level->row_start[r]);
    for (const LatticeRun& run : rows[r]) {
      for (int i = run.begin; i < run.end; ++i, ++at) {
        level->node_x[at] = i;
        if (cells && i < nx && RowContains(*cells, i)) level->flags[at] |= kCellActive;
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

Eigen::Vector3d NodePosition(const LatticeLevel& level, std::size_t n) {
  const auto row = std::upper_bound(level.row_start.begin(), level.row_start.end(), std::int32_t(n)) -
                   level.row_start.begin() - 1;
  const int j = int(row % (level.cells.y() + 1)), k = int(row / (level.cells.y() + 1));
  return Eigen::Vector3d(level.node_x[n], j, k) * double(1 << level.shift);
}


double EvaluateField(const std::vector<LatticeLevel>& levels, int index, const Eigen::Vector3d& u,
                     Eigen::Vector3d* gradient) {
  for (; index >= 0; --index) {
    const LatticeLevel& level = levels[std::size_t(index)];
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


PoissonLattice BuildLattice(const PointCloud& cloud, const SurfaceOptions& options) {
  PoissonLattice lattice;
  Eigen::AlignedBox3d box;
  for (const Eigen::Vector3f& p : cloud.positions) box.extend(p.cast<double>());
  const double extent = box.sizes().maxCoeff();
  const double margin = 0.5 * (options.scale - 1.0) * extent;
  lattice.depth = options.depth;
  lattice.h = options.scale * extent / double(1 << lattice.depth);
  lattice.first_depth = std::min(lattice.depth, 4);
  const int coarse_shift = lattice.depth - lattice.first_depth;
  const double coarse_h = lattice.h * double(1 << coarse_shift);
  // The origin lies on the coarsest lattice and the finest lattice is the
  // world's (node i at i * lattice.h), as marching tetrahedra expects.
  Eigen::Vector3i coarse_cells;
  for (int a = 0; a < 3; ++a) {
    const double lo = std::floor((box.min()[a] - margin) / coarse_h);
    const double hi = std::ceil((box.max()[a] + margin) / coarse_h);
    lattice.origin[a] = (long long)lo * (1LL << coarse_shift);
    coarse_cells[a] = std::max(1, int(hi - lo));
  }
  lattice.finest_cells = coarse_cells * (1 << coarse_shift);
  if (lattice.finest_cells.maxCoeff() >= (1 << 21)) throw InputError("surface: depth too large for the lattice");

  const std::size_t n = cloud.size();
  std::vector<std::uint64_t> codes(n);
  std::vector<Eigen::Vector3d> local(n);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t s) {
    local[s] = cloud.positions[s].cast<double>() / lattice.h - lattice.origin.cast<double>();
    std::uint64_t code = 0;
    for (int a = 0; a < 3; ++a) {
      const std::uint64_t c = std::uint64_t(std::clamp(int(std::floor(local[s][a])), 0, lattice.finest_cells[a] - 1));
      code |= SpreadBits(c) << a;
    }
    codes[s] = code;
  });
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return codes[a] < codes[b]; });
  lattice.samples.position.resize(n);
  lattice.samples.normal.resize(n);
  lattice.samples.morton.resize(n);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t s) {
    lattice.samples.position[s] = local[order[s]];
    lattice.samples.normal[s] = cloud.normals[order[s]].normalized();
    lattice.samples.morton[s] = codes[order[s]];
  });
  EstimateAreas(&lattice);
  return lattice;
}


std::vector<LatticeRow> WholeBoxRows(const LatticeLevel& level) {
  std::vector<LatticeRow> rows(std::size_t(level.cells.y()) * std::size_t(level.cells.z()), LatticeRow{{0, level.cells.x()}});
  return rows;
}

// The cells of the samples and of the coarser level's surface, grown by band_cells in every direction.
std::vector<LatticeRow> BandRows(const LatticeLevel& level, const PoissonLattice& lattice, const LatticeLevel& coarser,
                                 int band_cells) {
  const int nx = level.cells.x(), ny = level.cells.y(), nz = level.cells.z();
  const std::size_t num_rows = std::size_t(ny) * std::size_t(nz);
  std::vector<std::vector<int>> seeds(num_rows);
  auto add = [&](int i, int j, int k) {
    if (i >= 0 && j >= 0 && k >= 0 && i < nx && j < ny && k < nz) {
      seeds[std::size_t(j) + std::size_t(ny) * std::size_t(k)].push_back(i);
    }
  };
  const int shift = level.shift;
  for (std::size_t s = 0; s < lattice.samples.morton.size(); ++s) {
    if (s > 0 && lattice.samples.morton[s] >> (3 * shift) == lattice.samples.morton[s - 1] >> (3 * shift)) continue;
    const Eigen::Vector3d v = lattice.samples.position[s] / double(1 << shift);
    add(int(std::floor(v.x())), int(std::floor(v.y())), int(std::floor(v.z())));
  }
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
  const int b = band_cells;
  std::vector<LatticeRow> rows(num_rows);
  tbb::parallel_for(std::size_t(0), num_rows, [&](std::size_t r) {
    std::vector<int>& xs = seeds[r];
    std::sort(xs.begin(), xs.end());
    for (int x : xs) rows[r].push_back({std::max(0, x - b), std::min(nx, x + b + 1)});
    NormalizeRow(&rows[r]);
  });
  // Grow along y, then along z: the union of the rows within b.
  for (int axis = 1; axis <= 2; ++axis) {
    std::vector<LatticeRow> grown(num_rows);
    tbb::parallel_for(std::size_t(0), num_rows, [&](std::size_t r) {
      const int j = int(r % std::size_t(ny)), k = int(r / std::size_t(ny));
      for (int d = -b; d <= b; ++d) {
        const int jj = axis == 1 ? j + d : j, kk = axis == 2 ? k + d : k;
        if (jj < 0 || kk < 0 || jj >= ny || kk >= nz) continue;
        const LatticeRow& source = rows[std::size_t(jj) + std::size_t(ny) * std::size_t(kk)];
        grown[r].insert(grown[r].end(), source.begin(), source.end());
      }
      NormalizeRow(&grown[r]);
    });
    rows = std::move(grown);
  }
  return rows;
}

}  // namespace polescan
