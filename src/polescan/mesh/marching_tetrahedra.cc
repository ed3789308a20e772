#include "polescan/mesh/marching_tetrahedra.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "polescan/mesh/cell_map.h"
#include "polescan/util/error.h"

namespace polescan {
namespace {

// Triangles of one positively oriented tetrahedron (det[v1-v0, v2-v0, v3-v0] > 0)
// for each inside-mask (bit v: vertex v inside). A triangle is three tet edges,
// each a pair of tet vertices; a quad is four, in cyclic order.
struct TetCase {
  int count = 0;  // 0, 3 (triangle) or 4 (quad)
  std::array<std::array<int, 2>, 4> edges{};
};

std::array<TetCase, 16> MakeTetCases() {
  // Even permutations of (0,1,2,3) starting with each vertex, and with each pair.
  const int single[4][4] = {{0, 1, 2, 3}, {1, 0, 3, 2}, {2, 0, 1, 3}, {3, 0, 2, 1}};
  std::array<TetCase, 16> cases{};
  for (int mask = 0; mask < 16; ++mask) {
    int inside[4], outside[4], ni = 0, no = 0;
    for (int v = 0; v < 4; ++v) {
      if (mask & (1 << v)) inside[ni++] = v;
      else outside[no++] = v;
    }
    TetCase& c = cases[std::size_t(mask)];
    if (ni == 1 || ni == 3) {
      // The lone vertex and an even permutation starting with it. With one
      // vertex inside, (i j, i k, i l) faces away from it; with one outside,
      // the reverse faces towards it.
      const int lone = ni == 1 ? inside[0] : outside[0];
      const int* p = single[lone];
      c.count = 3;
      if (ni == 1) c.edges = {{{p[0], p[1]}, {p[0], p[2]}, {p[0], p[3]}, {0, 0}}};
      else c.edges = {{{p[0], p[1]}, {p[0], p[3]}, {p[0], p[2]}, {0, 0}}};
    } else if (ni == 2) {
      // An even permutation (i, j, k, l) with i, j inside: quad (ik, il, jl, jk).
      int p[4] = {inside[0], inside[1], outside[0], outside[1]};
      const int sign = [&] {  // parity of p
        int inversions = 0;
        for (int a = 0; a < 4; ++a)
          for (int b = a + 1; b < 4; ++b) inversions += p[a] > p[b];
        return inversions % 2;
      }();
      if (sign) std::swap(p[2], p[3]);
      c.count = 4;
      c.edges = {{{p[0], p[2]}, {p[0], p[3]}, {p[1], p[3]}, {p[1], p[2]}}};
    }
  }
  return cases;
}

// The 6 tetrahedra of a cube (corner c = dx + 2 dy + 4 dz): 0 -> e_a -> e_a + e_b -> 7
// for every permutation (a, b) of the axes; `positive` when the permutation is even.
struct CubeTet {
  std::array<int, 4> corners;
  bool positive;
};

std::array<CubeTet, 6> MakeCubeTets() {
  const int perms[6][3] = {{0, 1, 2}, {1, 2, 0}, {2, 0, 1}, {0, 2, 1}, {2, 1, 0}, {1, 0, 2}};
  std::array<CubeTet, 6> tets{};
  for (int t = 0; t < 6; ++t) {
    const int a = 1 << perms[t][0], b = 1 << perms[t][1];
    tets[std::size_t(t)] = {{0, a, a | b, 7}, t < 3};
  }
  return tets;
}

const std::array<TetCase, 16> kTetCases = MakeTetCases();
const std::array<CubeTet, 6> kCubeTets = MakeCubeTets();

// Corners of each cube face, for the growth step: (axis, side) -> 4 corners.
bool FaceIsCrossed(const std::array<double, 8>& f, int axis, int side) {
  bool any_in = false, any_out = false;
  for (int c = 0; c < 8; ++c) {
    if (((c >> axis) & 1) != side) continue;
    (f[std::size_t(c)] < 0 ? any_in : any_out) = true;
  }
  return any_in && any_out;
}

bool HasSignChange(const std::array<double, 8>& f) {
  bool any_in = false, any_out = false;
  for (double v : f) (v < 0 ? any_in : any_out) = true;
  return any_in && any_out;
}

// Lattice nodes with their field values, and for each cell its 8 corner nodes.
class NodeStore {
 public:
  NodeStore(const BatchField& field, double spacing) : field_(field), spacing_(spacing) {}
  // Adds cells (their corner nodes, evaluated in one batch); returns the index
  // of the first added cell.
  std::size_t AddCells(const std::vector<std::uint64_t>& cells) {
    const std::size_t first = cell_keys_.size();
    std::vector<Eigen::Vector3d> points;
    for (std::uint64_t cell : cells) {
      const CellIndex c = UnpackCell(cell);
      std::array<std::int32_t, 8> corners{};
      for (int corner = 0; corner < 8; ++corner) {
        const std::int64_t i = c.i + (corner & 1), j = c.j + ((corner >> 1) & 1), k = c.k + ((corner >> 2) & 1);
        const auto [index, inserted] = index_.Insert(PackCell(i, j, k), std::int32_t(values_.size() + points.size()));
        if (inserted) points.emplace_back(double(i) * spacing_, double(j) * spacing_, double(k) * spacing_);
        corners[std::size_t(corner)] = index;
      }
      cell_keys_.push_back(cell);
      cell_corners_.push_back(corners);
    }
    if (!points.empty()) {
      std::vector<double> values;
      field_(points, &values);
      if (values.size() != points.size()) throw InternalError("marching tetrahedra: field returned a wrong count");
      values_.insert(values_.end(), values.begin(), values.end());
    }
    return first;
  }
  std::size_t num_cells() const { return cell_keys_.size(); }
  std::size_t num_nodes() const { return values_.size(); }
  std::uint64_t key(std::size_t cell) const { return cell_keys_[cell]; }
  const std::array<std::int32_t, 8>& corner_nodes(std::size_t cell) const { return cell_corners_[cell]; }
  std::array<double, 8> Corners(std::size_t cell) const {
    std::array<double, 8> f{};
    for (int k = 0; k < 8; ++k) f[std::size_t(k)] = values_[std::size_t(cell_corners_[cell][std::size_t(k)])];
    return f;
  }

 private:
  const BatchField& field_;
  double spacing_;
  CellMap index_{1 << 16};
  std::vector<double> values_;
  std::vector<std::uint64_t> cell_keys_;
  std::vector<std::array<std::int32_t, 8>> cell_corners_;
};

}  // namespace

void MarchingOptions::Check() const {
  if (!(spacing_mm >= 0.1 && spacing_mm <= 100)) throw InputError("marching: spacing_mm must be in [0.1, 100]");
  if (coarse_levels < 0 || coarse_levels > 8) throw InputError("marching: coarse_levels must be in [0, 8]");
  if (!(lipschitz >= 1 && lipschitz <= 10)) throw InputError("marching: lipschitz must be in [1, 10]");
  if (!(min_edge_fraction >= 0 && min_edge_fraction < 0.1)) {
    throw InputError("marching: min_edge_fraction must be in [0, 0.1)");
  }
}

namespace {

// Lower and upper corners of cube (i, j, k) of edge `size`.
std::pair<Eigen::Vector3d, Eigen::Vector3d> CubeBox(std::int64_t i, std::int64_t j, std::int64_t k, double size) {
  const Eigen::Vector3d lower(double(i) * size, double(j) * size, double(k) * size);
  return std::make_pair(lower, Eigen::Vector3d(lower.array() + size));
}

// Candidate cells around the seeds: each seed's cell and its 26 neighbours.
std::vector<CellIndex> CellsAroundSeeds(const std::vector<Eigen::Vector3d>& seeds, double h, const CellFilter& filter) {
  std::vector<CellIndex> cubes;
  for (const Eigen::Vector3d& seed : seeds) {
    const Eigen::Vector3d cell = (seed / h).array().floor();
    for (int di = -1; di <= 1; ++di)
      for (int dj = -1; dj <= 1; ++dj)
        for (int dk = -1; dk <= 1; ++dk) {
          const CellIndex c{std::int64_t(cell.x()) + di, std::int64_t(cell.y()) + dj, std::int64_t(cell.z()) + dk};
          const auto [lower, upper] = CubeBox(c.i, c.j, c.k, h);
          if (!filter || filter(lower, upper)) cubes.push_back(c);
        }
  }
  return cubes;
}

// Candidate cells from a coarse-to-fine search of `bounds`: cubes of
// 2^coarse_levels cells are split while their centre value allows the surface
// to pass through them. Adds the centre evaluations to *evaluations.
std::vector<CellIndex> CellsFromCoarseSearch(const BatchField& field, const Eigen::AlignedBox3d& bounds,
                                             const MarchingOptions& options, const CellFilter& filter,
                                             std::size_t* evaluations) {
  const double h = options.spacing_mm;
  const int levels = options.coarse_levels;
  std::vector<CellIndex> cubes;
  double size = h * double(1 << levels);
  {
    const Eigen::Vector3d lo = (bounds.min() / size).array().floor(), hi = (bounds.max() / size).array().floor();
    for (std::int64_t i = std::int64_t(lo.x()); i <= std::int64_t(hi.x()); ++i)
      for (std::int64_t j = std::int64_t(lo.y()); j <= std::int64_t(hi.y()); ++j)
        for (std::int64_t k = std::int64_t(lo.z()); k <= std::int64_t(hi.z()); ++k) cubes.push_back({i, j, k});
  }
  for (int level = levels;; --level) {
    size = h * double(1 << level);
    std::vector<CellIndex> wanted;
    std::vector<Eigen::Vector3d> centres;
    for (const CellIndex& c : cubes) {
      const auto [lower, upper] = CubeBox(c.i, c.j, c.k, size);
      if (filter && !filter(lower, upper)) continue;
      wanted.push_back(c);
      centres.push_back(0.5 * (lower + upper));
    }
    std::vector<double> values;
    if (!centres.empty()) field(centres, &values);
    *evaluations += centres.size();
    const double reach = options.lipschitz * 0.5 * std::sqrt(3.0) * size;
    cubes.clear();
    for (std::size_t n = 0; n < wanted.size(); ++n) {
      if (std::abs(values[n]) > reach) continue;
      const CellIndex& c = wanted[n];
      if (level == 0) {
        cubes.push_back(c);
      } else {
        for (int child = 0; child < 8; ++child) {
          cubes.push_back({2 * c.i + (child & 1), 2 * c.j + ((child >> 1) & 1), 2 * c.k + ((child >> 2) & 1)});
        }
      }
    }
    if (level == 0) break;
  }
  return cubes;
}

// Evaluates the candidates' corners, keeps the cells the surface crosses, and
// grows across crossed faces until no crossed face leads out of the set.
// Returns the crossed cells (indices in `nodes`) in lattice order, so that the
// mesh does not depend on how they were found.
std::vector<std::size_t> CrossedCells(const std::vector<CellIndex>& cubes, double h, const CellFilter& filter,
                                      NodeStore* nodes, int* grown) {
  std::vector<std::uint64_t> candidates;
  candidates.reserve(cubes.size());
  for (const CellIndex& c : cubes) candidates.push_back(PackCell(c.i, c.j, c.k));
  std::sort(candidates.begin(), candidates.end());
  candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
  nodes->AddCells(candidates);
  CellMap visited(candidates.size() * 2);
  std::vector<std::size_t> kept, frontier;  // cell indices in `nodes`
  for (std::size_t cell = 0; cell < nodes->num_cells(); ++cell) {
    visited.Insert(nodes->key(cell), 1);
    if (HasSignChange(nodes->Corners(cell))) frontier.push_back(cell);
  }
  *grown = 0;
  while (!frontier.empty()) {
    kept.insert(kept.end(), frontier.begin(), frontier.end());
    std::vector<std::uint64_t> next;
    for (std::size_t cell : frontier) {
      const auto f = nodes->Corners(cell);
      const CellIndex c = UnpackCell(nodes->key(cell));
      for (int axis = 0; axis < 3; ++axis) {
        for (int side = 0; side < 2; ++side) {
          if (!FaceIsCrossed(f, axis, side)) continue;
          CellIndex n = c;
          (axis == 0 ? n.i : axis == 1 ? n.j : n.k) += side ? 1 : -1;
          const std::uint64_t key = PackCell(n.i, n.j, n.k);
          if (!visited.Insert(key, 1).second) continue;
          const auto [lower, upper] = CubeBox(n.i, n.j, n.k, h);
          if (filter && !filter(lower, upper)) continue;
          next.push_back(key);
        }
      }
    }
    std::sort(next.begin(), next.end());
    const std::size_t first = nodes->AddCells(next);
    frontier.clear();
    for (std::size_t cell = first; cell < nodes->num_cells(); ++cell) {
      if (HasSignChange(nodes->Corners(cell))) frontier.push_back(cell);
    }
    *grown += int(frontier.size());
  }
  std::sort(kept.begin(), kept.end(), [&](std::size_t a, std::size_t b) { return nodes->key(a) < nodes->key(b); });
  return kept;
}

// Triangles, cell by cell. A vertex lies on the lattice edge from node n in
// direction d (1..7, the corner offset bits): its id is kept at n * 7 + d - 1,
// so every cell and tetrahedron using that edge shares it.
class TriangleEmitter {
 public:
  TriangleEmitter(const NodeStore& nodes, double h, double min_edge_fraction)
      : nodes_(nodes), h_(h), eps_(min_edge_fraction), edge_vertex_(nodes.num_nodes() * 7, -1) {}

  void EmitCell(std::size_t cell) {
    const CellIndex c = UnpackCell(nodes_.key(cell));
    const auto& corner_nodes = nodes_.corner_nodes(cell);
    const auto f = nodes_.Corners(cell);
    for (const CubeTet& tet : kCubeTets) {
      int mask = 0;
      for (int v = 0; v < 4; ++v) mask |= (f[std::size_t(tet.corners[std::size_t(v)])] < 0) << v;
      const TetCase& tc = kTetCases[std::size_t(mask)];
      if (tc.count == 0) continue;
      int ids[4];
      for (int e = 0; e < tc.count; ++e) {
        ids[e] = VertexOnEdge(c, corner_nodes, f, tet.corners[std::size_t(tc.edges[std::size_t(e)][0])],
                              tet.corners[std::size_t(tc.edges[std::size_t(e)][1])]);
      }
      EmitTet(tet, tc.count, ids);
    }
  }

  TriangleMesh Take() { return std::move(mesh_); }

 private:
  int VertexOnEdge(const CellIndex& c, const std::array<std::int32_t, 8>& corner_nodes, const std::array<double, 8>& f,
                   int corner_a, int corner_b) {
    // corner_a's bits are a subset of corner_b's: the edge runs up the lattice
    // from corner_a, the same edge from every cell and tet.
    if ((corner_a & corner_b) != corner_a) std::swap(corner_a, corner_b);
    const int d = corner_b ^ corner_a;
    std::int32_t& id = edge_vertex_[std::size_t(corner_nodes[std::size_t(corner_a)]) * 7 + std::size_t(d - 1)];
    if (id < 0) {
      id = mesh_.num_vertices();
      const double fa = f[std::size_t(corner_a)], fb = f[std::size_t(corner_b)];
      const double t = std::clamp(fa / (fa - fb), eps_, 1.0 - eps_);
      const Eigen::Vector3d pa(double(c.i + (corner_a & 1)) * h_, double(c.j + ((corner_a >> 1) & 1)) * h_,
                               double(c.k + ((corner_a >> 2) & 1)) * h_);
      const Eigen::Vector3d step(double(d & 1) * h_, double((d >> 1) & 1) * h_, double((d >> 2) & 1) * h_);
      mesh_.vertices.push_back(pa + t * step);
    }
    return int(id);
  }

  // One triangle, or a quad split along its shorter diagonal.
  void EmitTet(const CubeTet& tet, int count, const int* ids) {
    auto emit = [&](int a, int b, int d) {
      if (tet.positive) mesh_.faces.push_back({a, b, d});
      else mesh_.faces.push_back({a, d, b});
    };
    if (count == 3) {
      emit(ids[0], ids[1], ids[2]);
      return;
    }
    const auto& v = mesh_.vertices;
    const double d02 = (v[std::size_t(ids[0])] - v[std::size_t(ids[2])]).squaredNorm();
    const double d13 = (v[std::size_t(ids[1])] - v[std::size_t(ids[3])]).squaredNorm();
    if (d02 <= d13) {
      emit(ids[0], ids[1], ids[2]);
      emit(ids[0], ids[2], ids[3]);
    } else {
      emit(ids[0], ids[1], ids[3]);
      emit(ids[1], ids[2], ids[3]);
    }
  }

  const NodeStore& nodes_;
  double h_, eps_;
  std::vector<std::int32_t> edge_vertex_;
  TriangleMesh mesh_;
};

}  // namespace

TriangleMesh MarchTetrahedra(const BatchField& field, const Eigen::AlignedBox3d& bounds, const MarchingOptions& options,
                             const CellFilter& filter, const std::vector<Eigen::Vector3d>& seeds,
                             MarchingSummary* summary) {
  options.Check();
  const double h = options.spacing_mm;
  // 1. Candidate cells: around the seeds, or from a coarse-to-fine search.
  std::size_t centre_evaluations = 0;
  const std::vector<CellIndex> cubes = seeds.empty()
                                           ? CellsFromCoarseSearch(field, bounds, options, filter, &centre_evaluations)
                                           : CellsAroundSeeds(seeds, h, filter);
  // 2-3. The cells the surface crosses, grown until closed.
  NodeStore nodes(field, h);
  int grown = 0;
  const std::vector<std::size_t> kept = CrossedCells(cubes, h, filter, &nodes, &grown);
  // 4. Triangles.
  TriangleEmitter emitter(nodes, h, options.min_edge_fraction);
  for (std::size_t cell : kept) emitter.EmitCell(cell);
  if (summary) {
    summary->cells = int(kept.size());
    summary->evaluations = int(centre_evaluations + nodes.num_nodes());
    summary->grown_cells = grown;
  }
  return emitter.Take();
}

}  // namespace polescan
