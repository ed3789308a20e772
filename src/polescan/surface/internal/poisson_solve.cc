#include "polescan/surface/internal/poisson_solve.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "polescan/surface/internal/deterministic_blocks.h"
#include "polescan/util/timer.h"

namespace polescan {
namespace {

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


// The system of one level: A x = b with A the graph Laplacian of the free
// nodes plus the cells' screening terms, b the divergence of the edge targets.
struct LevelSystem {
  std::vector<ScreenedCell> cells;
  std::vector<float> screening;                    // the cells' screening data (ScreenedCell::offset)
  std::array<std::vector<std::int32_t>, 8> colours;  // cells by the parity of their lowest node
  std::vector<float> rhs, diagonal;                // per node
};

// Splats the samples onto the level: edge targets t (per node, the edge to
// +x, +y, +z) and the screening matrices of the cells holding samples.
void Splat(const LatticeLevel& level, const PoissonLattice& lattice, double point_weight,
           std::vector<std::array<float, 3>>* targets, std::vector<ScreenedCell>* cells,
           std::vector<float>* screening_data) {
  targets->assign(level.size(), {0.0f, 0.0f, 0.0f});
  cells->clear();
  screening_data->clear();
  const double scale = 1.0 / double(1 << level.shift);
  const double inv_h2 = 1.0 / (level.h * level.h);
  const double screening = point_weight * inv_h2;  // alpha / h with alpha = point_weight / h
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
  for (std::size_t s = 0; s < lattice.samples.position.size(); ++s) {
    const Eigen::Vector3d v = lattice.samples.position[s] * scale;
    if (s == 0 || lattice.samples.morton[s] >> shift3 != lattice.samples.morton[s - 1] >> shift3) {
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
    const double area = lattice.samples.area[s];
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
    const Eigen::Vector3f& normal = lattice.samples.normal[s];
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

LevelSystem AssembleSystem(const LatticeLevel& level, const PoissonLattice& lattice, double point_weight) {
  LevelSystem system;
  std::vector<std::array<float, 3>> targets;
  std::vector<ScreenedCell>& cells = system.cells;
  std::vector<float>& screening = system.screening;
  Splat(level, lattice, point_weight, &targets, &cells, &screening);
  const std::size_t n = level.size();
  const auto& nb = level.neighbours;
  const auto& flags = level.flags;
  // Cells of one parity share no node, so each colour scatters in parallel without races.
  std::array<std::vector<std::int32_t>, 8>& colours = system.colours;
  for (std::size_t c = 0; c < cells.size(); ++c) {
    const int i = level.node_x[std::size_t(cells[c].corners[0])];
    const Eigen::Vector3d p = NodePosition(level, std::size_t(cells[c].corners[0])) / double(1 << level.shift);
    const int colour = (i & 1) | ((int(std::lround(p.y())) & 1) << 1) | ((int(std::lround(p.z())) & 1) << 2);
    colours[std::size_t(colour)].push_back(std::int32_t(c));
  }
  // Divergence of the targets; diagonal of the matrix.
  std::vector<float>& rhs = system.rhs;
  std::vector<float>& diagonal = system.diagonal;
  rhs.assign(n, 0.0f);
  diagonal.assign(n, 0.0f);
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
  return system;
}

// y = A x on the free nodes (0 elsewhere), using x at every node.
void ApplySystem(const LatticeLevel& level, const LevelSystem& system, const std::vector<float>& x,
                 std::vector<float>* y) {
  const std::size_t n = level.size();
  const auto& nb = level.neighbours;
  const auto& flags = level.flags;
  const std::vector<ScreenedCell>& cells = system.cells;
  const std::vector<float>& screening = system.screening;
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
  for (const auto& colour : system.colours) {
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
}

// Preconditioned (Jacobi) conjugate gradients on the free nodes, from the
// level's current values.
void ConjugateGradients(const LevelSystem& system, int max_iterations, double tolerance, LatticeLevel* level,
                        SurfaceLevel* summary) {
  const std::size_t n = level->size();
  const auto& flags = level->flags;
  const std::vector<float>& rhs = system.rhs;
  const std::vector<float>& diagonal = system.diagonal;
  std::vector<float>& x = level->value;
  std::vector<float> r(n), z(n), p(n, 0.0f), q(n);
  ApplySystem(*level, system, x, &q);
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
    ApplySystem(*level, system, p, &q);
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
double IsoValue(const PoissonLattice& lattice, const std::vector<LatticeLevel>& levels, int index) {
  const std::size_t n = lattice.samples.position.size();
  const double weighted = DeterministicSum(n, [&](std::size_t s) {
    return double(lattice.samples.area[s]) * EvaluateField(levels, index, lattice.samples.position[s]);
  });
  const double total = DeterministicSum(n, [&](std::size_t s) { return double(lattice.samples.area[s]); });
  return weighted / total;
}

}  // namespace

std::vector<LatticeLevel> SolveLevels(const PoissonLattice& lattice, const SurfaceOptions& options,
                                      std::vector<SurfaceLevel>* report) {
  std::vector<LatticeLevel> levels;
  for (int depth = lattice.first_depth; depth <= lattice.depth; ++depth) {
    const Stopwatch watch;
    LatticeLevel level;
    level.depth = depth;
    level.shift = lattice.depth - depth;
    level.h = lattice.h * double(1 << level.shift);
    level.cells = lattice.finest_cells / (1 << level.shift);
    const long long whole_nodes =
        (long long)(level.cells.x() + 1) * (level.cells.y() + 1) * (long long)(level.cells.z() + 1);
    const bool coarsest = levels.empty();
    const bool whole = coarsest || whole_nodes <= (long long)kWholeLevelNodes;
    BuildNodes(whole ? WholeBoxRows(level) : BandRows(level, lattice, levels.back(), options.band_cells), &level);
    level.value.assign(level.size(), 0.0f);
    if (!coarsest) {
      // Start from the coarser level's f; nodes not solved for keep it (Dirichlet).
      const int coarser = int(levels.size()) - 1;
      ParallelBlocks(level.size(), [&](std::size_t begin, std::size_t end) {
        for (std::size_t n = begin; n < end; ++n) level.value[n] = float(EvaluateField(levels, coarser, NodePosition(level, n)));
      });
    }
    SurfaceLevel summary;
    summary.depth = depth;
    summary.cell_mm = level.h;
    summary.nodes = (long long)level.size();
    summary.free_nodes = level.free_nodes;
    const LevelSystem system = AssembleSystem(level, lattice, options.point_weight);
    ConjugateGradients(system, coarsest ? std::max(500, options.max_iterations) : options.max_iterations,
                       coarsest ? 1e-7 : options.tolerance, &level, &summary);
    levels.push_back(std::move(level));
    levels.back().iso = IsoValue(lattice, levels, int(levels.size()) - 1);
    summary.seconds = watch.Seconds();
    if (report) report->push_back(summary);
  }
  return levels;
}

}  // namespace polescan
