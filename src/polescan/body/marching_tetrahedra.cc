#include "polescan/body/marching_tetrahedra.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "polescan/util/error.h"

namespace polescan {
namespace {

// Lattice coordinates are packed 20 bits per axis (offset so that negative
// indices work): +-524288 cells, 1.8 km at 3.5 mm.
constexpr int kBits = 20;
constexpr std::int64_t kOffset = std::int64_t(1) << (kBits - 1);
constexpr std::uint64_t kMask = (std::uint64_t(1) << kBits) - 1;

std::uint64_t Pack(std::int64_t i, std::int64_t j, std::int64_t k) {
  if (std::abs(i) >= kOffset || std::abs(j) >= kOffset || std::abs(k) >= kOffset) {
    throw InputError("marching tetrahedra: the region is too large for the lattice");
  }
  return (std::uint64_t(i + kOffset) << (2 * kBits)) | (std::uint64_t(j + kOffset) << kBits) | std::uint64_t(k + kOffset);
}

struct Index3 {
  std::int64_t i, j, k;
};

Index3 Unpack(std::uint64_t key) {
  return {std::int64_t((key >> (2 * kBits)) & kMask) - kOffset, std::int64_t((key >> kBits) & kMask) - kOffset,
          std::int64_t(key & kMask) - kOffset};
}

// uint64 -> int32, open addressing with linear probing. Insertion order only
// affects where keys sit, never what is found, so results are deterministic.
class KeyMap {
 public:
  explicit KeyMap(std::size_t expected = 1024) { Rehash(std::max<std::size_t>(64, 2 * expected)); }
  // The value for key, inserting `value` when absent; second = inserted.
  std::pair<std::int32_t, bool> Insert(std::uint64_t key, std::int32_t value) {
    if (2 * (size_ + 1) > keys_.size()) Rehash(keys_.size() * 2);
    std::size_t slot = Slot(key);
    while (keys_[slot] != kEmpty) {
      if (keys_[slot] == key) return {values_[slot], false};
      slot = (slot + 1) & mask_;
    }
    keys_[slot] = key;
    values_[slot] = value;
    ++size_;
    return {value, true};
  }
  // -1 when absent.
  std::int32_t Find(std::uint64_t key) const {
    std::size_t slot = Slot(key);
    while (keys_[slot] != kEmpty) {
      if (keys_[slot] == key) return values_[slot];
      slot = (slot + 1) & mask_;
    }
    return -1;
  }

 private:
  static constexpr std::uint64_t kEmpty = ~std::uint64_t(0);
  std::size_t Slot(std::uint64_t key) const {
    std::uint64_t z = key + 0x9e3779b97f4a7c15ULL;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return std::size_t(z ^ (z >> 31)) & mask_;
  }
  void Rehash(std::size_t capacity) {
    std::size_t n = 1;
    while (n < capacity) n <<= 1;
    std::vector<std::uint64_t> old_keys = std::move(keys_);
    std::vector<std::int32_t> old_values = std::move(values_);
    keys_.assign(n, kEmpty);
    values_.assign(n, 0);
    mask_ = n - 1;
    size_ = 0;
    for (std::size_t s = 0; s < old_keys.size(); ++s) {
      if (old_keys[s] != kEmpty) Insert(old_keys[s], old_values[s]);
    }
  }
  std::vector<std::uint64_t> keys_;
  std::vector<std::int32_t> values_;
  std::size_t mask_ = 0, size_ = 0;
};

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
      const Index3 c = Unpack(cell);
      std::array<std::int32_t, 8> corners{};
      for (int corner = 0; corner < 8; ++corner) {
        const std::int64_t i = c.i + (corner & 1), j = c.j + ((corner >> 1) & 1), k = c.k + ((corner >> 2) & 1);
        const auto [index, inserted] = index_.Insert(Pack(i, j, k), std::int32_t(values_.size() + points.size()));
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
  KeyMap index_{1 << 16};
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

TriangleMesh MarchTetrahedra(const BatchField& field, const Eigen::AlignedBox3d& bounds, const MarchingOptions& options,
                             const CellFilter& filter, const std::vector<Eigen::Vector3d>& seeds,
                             MarchingSummary* summary) {
  options.Check();
  const double h = options.spacing_mm;
  auto cell_box = [&](std::int64_t i, std::int64_t j, std::int64_t k, double size) {
    const Eigen::Vector3d lower(double(i) * size, double(j) * size, double(k) * size);
    return std::make_pair(lower, Eigen::Vector3d(lower.array() + size));
  };

  // 1. Candidate cells: around the seeds, or from a coarse-to-fine search.
  std::vector<Index3> cubes;
  std::size_t centre_evaluations = 0;
  if (!seeds.empty()) {
    for (const Eigen::Vector3d& seed : seeds) {
      const Eigen::Vector3d cell = (seed / h).array().floor();
      for (int di = -1; di <= 1; ++di)
        for (int dj = -1; dj <= 1; ++dj)
          for (int dk = -1; dk <= 1; ++dk) {
            const Index3 c{std::int64_t(cell.x()) + di, std::int64_t(cell.y()) + dj, std::int64_t(cell.z()) + dk};
            const auto [lower, upper] = cell_box(c.i, c.j, c.k, h);
            if (!filter || filter(lower, upper)) cubes.push_back(c);
          }
    }
  } else {
    const int levels = options.coarse_levels;
    double size = h * double(1 << levels);
    {
      const Eigen::Vector3d lo = (bounds.min() / size).array().floor(), hi = (bounds.max() / size).array().floor();
      for (std::int64_t i = std::int64_t(lo.x()); i <= std::int64_t(hi.x()); ++i)
        for (std::int64_t j = std::int64_t(lo.y()); j <= std::int64_t(hi.y()); ++j)
          for (std::int64_t k = std::int64_t(lo.z()); k <= std::int64_t(hi.z()); ++k) cubes.push_back({i, j, k});
    }
    for (int level = levels;; --level) {
      size = h * double(1 << level);
      std::vector<Index3> wanted;
      std::vector<Eigen::Vector3d> centres;
      for (const Index3& c : cubes) {
        const auto [lower, upper] = cell_box(c.i, c.j, c.k, size);
        if (filter && !filter(lower, upper)) continue;
        wanted.push_back(c);
        centres.push_back(0.5 * (lower + upper));
      }
      std::vector<double> values;
      if (!centres.empty()) field(centres, &values);
      centre_evaluations += centres.size();
      const double reach = options.lipschitz * 0.5 * std::sqrt(3.0) * size;
      cubes.clear();
      for (std::size_t n = 0; n < wanted.size(); ++n) {
        if (std::abs(values[n]) > reach) continue;
        const Index3& c = wanted[n];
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
  }

  // 2. Corner values of the candidates; keep the cells the surface crosses.
  NodeStore nodes(field, h);
  std::vector<std::uint64_t> candidates;
  candidates.reserve(cubes.size());
  for (const Index3& c : cubes) candidates.push_back(Pack(c.i, c.j, c.k));
  std::sort(candidates.begin(), candidates.end());
  candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
  nodes.AddCells(candidates);
  KeyMap visited(candidates.size() * 2);
  std::vector<std::size_t> kept, frontier;  // cell indices in `nodes`
  for (std::size_t cell = 0; cell < nodes.num_cells(); ++cell) {
    visited.Insert(nodes.key(cell), 1);
    if (HasSignChange(nodes.Corners(cell))) frontier.push_back(cell);
  }

  // 3. Grow across crossed faces until no crossed face leads out of the set.
  int grown = 0;
  while (!frontier.empty()) {
    kept.insert(kept.end(), frontier.begin(), frontier.end());
    std::vector<std::uint64_t> next;
    for (std::size_t cell : frontier) {
      const auto f = nodes.Corners(cell);
      const Index3 c = Unpack(nodes.key(cell));
      for (int axis = 0; axis < 3; ++axis) {
        for (int side = 0; side < 2; ++side) {
          if (!FaceIsCrossed(f, axis, side)) continue;
          Index3 n = c;
          (axis == 0 ? n.i : axis == 1 ? n.j : n.k) += side ? 1 : -1;
          const std::uint64_t key = Pack(n.i, n.j, n.k);
          if (!visited.Insert(key, 1).second) continue;
          const auto [lower, upper] = cell_box(n.i, n.j, n.k, h);
          if (filter && !filter(lower, upper)) continue;
          next.push_back(key);
        }
      }
    }
    std::sort(next.begin(), next.end());
    const std::size_t first = nodes.AddCells(next);
    frontier.clear();
    for (std::size_t cell = first; cell < nodes.num_cells(); ++cell) {
      if (HasSignChange(nodes.Corners(cell))) frontier.push_back(cell);
    }
    grown += int(frontier.size());
  }
  // Lattice order, so the mesh does not depend on how the cells were found.
  std::sort(kept.begin(), kept.end(), [&](std::size_t a, std::size_t b) { return nodes.key(a) < nodes.key(b); });

  // 4. Triangles, cell by cell. A vertex lies on the lattice edge from node n
  // in direction d (1..7, the corner offset bits): its id is kept at n * 7 + d - 1.
  TriangleMesh mesh;
  std::vector<std::int32_t> edge_vertex(nodes.num_nodes() * 7, -1);
  const double eps = options.min_edge_fraction;
  for (std::size_t cell : kept) {
    const Index3 c = Unpack(nodes.key(cell));
    const auto& corner_nodes = nodes.corner_nodes(cell);
    const auto f = nodes.Corners(cell);
    auto vertex_on_edge = [&](int corner_a, int corner_b) {
      // corner_a's bits are a subset of corner_b's: the edge runs up the lattice
      // from corner_a, the same edge from every cell and tet.
      if ((corner_a & corner_b) != corner_a) std::swap(corner_a, corner_b);
      const int d = corner_b ^ corner_a;
      std::int32_t& id = edge_vertex[std::size_t(corner_nodes[std::size_t(corner_a)]) * 7 + std::size_t(d - 1)];
      if (id < 0) {
        id = mesh.num_vertices();
        const double fa = f[std::size_t(corner_a)], fb = f[std::size_t(corner_b)];
        const double t = std::clamp(fa / (fa - fb), eps, 1.0 - eps);
        const Eigen::Vector3d pa(double(c.i + (corner_a & 1)) * h, double(c.j + ((corner_a >> 1) & 1)) * h,
                                 double(c.k + ((corner_a >> 2) & 1)) * h);
        const Eigen::Vector3d step(double(d & 1) * h, double((d >> 1) & 1) * h, double((d >> 2) & 1) * h);
        mesh.vertices.push_back(pa + t * step);
      }
      return int(id);
    };
    for (const CubeTet& tet : kCubeTets) {
      int mask = 0;
      for (int v = 0; v < 4; ++v) mask |= (f[std::size_t(tet.corners[std::size_t(v)])] < 0) << v;
      const TetCase& tc = kTetCases[std::size_t(mask)];
      if (tc.count == 0) continue;
      int ids[4];
      for (int e = 0; e < tc.count; ++e) {
        ids[e] = vertex_on_edge(tet.corners[std::size_t(tc.edges[std::size_t(e)][0])],
                                tet.corners[std::size_t(tc.edges[std::size_t(e)][1])]);
      }
      auto emit = [&](int a, int b, int d) {
        if (tet.positive) mesh.faces.push_back({a, b, d});
        else mesh.faces.push_back({a, d, b});
      };
      if (tc.count == 3) {
        emit(ids[0], ids[1], ids[2]);
      } else {
        // Split the quad along its shorter diagonal.
        const auto& v = mesh.vertices;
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
    }
  }
  if (summary) {
    summary->cells = int(kept.size());
    summary->evaluations = int(centre_evaluations + nodes.num_nodes());
    summary->grown_cells = grown;
  }
  return mesh;
}

}  // namespace polescan
