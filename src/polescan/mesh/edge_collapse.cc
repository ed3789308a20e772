#include "polescan/mesh/edge_collapse.h"

#include <algorithm>

namespace polescan {
namespace {

// Per-vertex face lists in one pool (a list that outgrows its room moves to
// the end of the pool): far fewer allocations than a vector per vertex.
class FaceLists {
 public:
  explicit FaceLists(const TriangleMesh& mesh) {
    const std::size_t n = mesh.vertices.size();
    start_.assign(n, 0);
    size_.assign(n, 0);
    capacity_.assign(n, 0);
    for (const auto& f : mesh.faces) {
      for (int v : f) ++capacity_[std::size_t(v)];
    }
    std::size_t total = 0;
    for (std::size_t v = 0; v < n; ++v) {
      capacity_[v] += 4;  // room for a few collapses before moving
      start_[v] = total;
      total += std::size_t(capacity_[v]);
    }
    pool_.assign(total, -1);
    for (int f = 0; f < int(mesh.faces.size()); ++f) {
      for (int v : mesh.faces[std::size_t(f)]) Push(v, f);
    }
  }
  void Push(int v, int face) {
    const std::size_t i = std::size_t(v);
    if (size_[i] == capacity_[i]) {
      const std::size_t moved = pool_.size();
      pool_.resize(moved + std::size_t(2 * capacity_[i]), -1);
      std::copy(pool_.begin() + std::ptrdiff_t(start_[i]), pool_.begin() + std::ptrdiff_t(start_[i] + std::size_t(size_[i])),
                pool_.begin() + std::ptrdiff_t(moved));
      start_[i] = moved;
      capacity_[i] *= 2;
    }
    pool_[start_[i] + std::size_t(size_[i]++)] = face;
  }
  const int* begin(int v) const { return pool_.data() + start_[std::size_t(v)]; }
  const int* end(int v) const { return begin(v) + size_[std::size_t(v)]; }
  // Keeps only the faces for which `keep` holds.
  template <typename Keep>
  void Filter(int v, Keep keep) {
    int* first = pool_.data() + start_[std::size_t(v)];
    int kept = 0;
    for (int k = 0; k < size_[std::size_t(v)]; ++k) {
      if (keep(first[k])) first[kept++] = first[k];
    }
    size_[std::size_t(v)] = kept;
  }
  void Clear(int v) { size_[std::size_t(v)] = 0; }

 private:
  std::vector<int> pool_;
  std::vector<std::size_t> start_;
  std::vector<int> size_, capacity_;
};

struct Collapser {
  TriangleMesh& mesh;
  FaceLists vertex_faces;
  std::vector<char> face_alive, vertex_alive;

  explicit Collapser(TriangleMesh& m)
      : mesh(m), vertex_faces(m), face_alive(m.faces.size(), 1), vertex_alive(m.vertices.size(), 1) {}

  void Neighbours(int v, std::vector<int>* out) const {
    out->clear();
    for (const int* it = vertex_faces.begin(v); it != vertex_faces.end(v); ++it) {
      const int f = *it;
      if (!face_alive[std::size_t(f)]) continue;
      for (int u : mesh.faces[std::size_t(f)]) {
        if (u != v) out->push_back(u);
      }
    }
    std::sort(out->begin(), out->end());
    out->erase(std::unique(out->begin(), out->end()), out->end());
  }

  static Eigen::Vector3d Normal(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
    return (b - a).cross(c - a);
  }

  // Collapses edge (a, b) into a at the midpoint when that is safe.
  bool TryCollapse(int a, int b, int pass, std::vector<int>* na, std::vector<int>* nb) {
    int edge_faces[2], count = 0;
    for (const int* it = vertex_faces.begin(a); it != vertex_faces.end(a); ++it) {
      const int f = *it;
      if (!face_alive[std::size_t(f)]) continue;
      const auto& face = mesh.faces[std::size_t(f)];
      if (face[0] == b || face[1] == b || face[2] == b) {
        if (count == 2) return false;  // non-manifold edge: leave it
        edge_faces[count++] = f;
      }
    }
    if (count != 2) return false;  // a boundary edge
    // Link condition: a and b have exactly the two opposite vertices in common.
    Neighbours(a, na);
    Neighbours(b, nb);
    int common = 0;
    for (std::size_t i = 0, j = 0; i < na->size() && j < nb->size();) {
      if ((*na)[i] < (*nb)[j]) ++i;
      else if ((*nb)[j] < (*na)[i]) ++j;
      else {
        ++common;
        ++i;
        ++j;
      }
    }
    if (common != 2 || na->size() < 4 || nb->size() < 4) return false;
    const Eigen::Vector3d midpoint = 0.5 * (mesh.vertices[std::size_t(a)] + mesh.vertices[std::size_t(b)]);
    // No surrounding face may turn by more than 60 degrees or degenerate.
    for (int v : {a, b}) {
      for (const int* it = vertex_faces.begin(v); it != vertex_faces.end(v); ++it) {
        const int f = *it;
        if (!face_alive[std::size_t(f)] || f == edge_faces[0] || f == edge_faces[1]) continue;
        const auto& face = mesh.faces[std::size_t(f)];
        Eigen::Vector3d p[3], q[3];
        for (int k = 0; k < 3; ++k) {
          p[k] = mesh.vertices[std::size_t(face[std::size_t(k)])];
          q[k] = face[std::size_t(k)] == a || face[std::size_t(k)] == b ? midpoint : p[k];
        }
        const Eigen::Vector3d before = Normal(p[0], p[1], p[2]), after = Normal(q[0], q[1], q[2]);
        const double nb_len = before.norm(), na_len = after.norm();
        if (!(na_len > 1e-12) || before.dot(after) < 0.5 * nb_len * na_len) return false;
      }
    }
    // Collapse: b's faces now use a; the edge's two faces go.
    face_alive[std::size_t(edge_faces[0])] = 0;
    face_alive[std::size_t(edge_faces[1])] = 0;
    for (const int* it = vertex_faces.begin(b); it != vertex_faces.end(b); ++it) {
      const int f = *it;
      if (!face_alive[std::size_t(f)]) continue;
      for (int& v : mesh.faces[std::size_t(f)]) {
        if (v == b) v = a;
      }
    }
    // (Copied out first: pushing may move a's list within the pool.)
    std::vector<int>& moving = *nb;
    moving.assign(vertex_faces.begin(b), vertex_faces.end(b));
    for (int f : moving) {
      if (face_alive[std::size_t(f)]) vertex_faces.Push(a, f);
    }
    vertex_faces.Clear(b);
    vertex_faces.Filter(a, [&](int f) { return face_alive[std::size_t(f)] != 0; });
    mesh.vertices[std::size_t(a)] = midpoint;
    vertex_alive[std::size_t(b)] = 0;
    (void)pass;
    return true;
  }
};

}  // namespace

EdgeCollapseSummary CollapseShortEdges(TriangleMesh* mesh, double max_length, int max_passes,
                                       const std::function<bool(const Eigen::Vector3d&)>& frozen) {
  EdgeCollapseSummary summary;
  summary.vertices_before = mesh->num_vertices();
  Collapser c(*mesh);
  std::vector<char> fixed(mesh->vertices.size(), 0);
  if (frozen) {
    for (std::size_t v = 0; v < mesh->vertices.size(); ++v) fixed[v] = frozen(mesh->vertices[v]);
  }
  const double max_length2 = max_length * max_length;
  std::vector<int> na, nb;
  for (int pass = 0; pass < max_passes; ++pass) {
    int collapsed = 0;
    for (int f = 0; f < mesh->num_faces(); ++f) {
      if (!c.face_alive[std::size_t(f)]) continue;
      for (int k = 0; k < 3 && c.face_alive[std::size_t(f)]; ++k) {
        const auto& face = mesh->faces[std::size_t(f)];
        const int a = face[std::size_t(k)], b = face[std::size_t((k + 1) % 3)];
        if (a > b) continue;  // each edge once: from the face where it runs upwards
        if (fixed[std::size_t(a)] || fixed[std::size_t(b)]) continue;
        if ((mesh->vertices[std::size_t(a)] - mesh->vertices[std::size_t(b)]).squaredNorm() >= max_length2) continue;
        if (c.TryCollapse(a, b, pass, &na, &nb)) ++collapsed;
      }
    }
    summary.collapsed += collapsed;
    summary.passes = pass + 1;
    if (collapsed < mesh->num_vertices() / 100) break;
  }
  // Compact: surviving vertices in their old order, surviving faces likewise.
  std::vector<int> index(mesh->vertices.size(), -1);
  TriangleMesh out;
  for (std::size_t v = 0; v < mesh->vertices.size(); ++v) {
    if (!c.vertex_alive[v]) continue;
    index[v] = out.num_vertices();
    out.vertices.push_back(mesh->vertices[v]);
    if (!mesh->vertex_labels.empty()) out.vertex_labels.push_back(mesh->vertex_labels[v]);
  }
  for (std::size_t f = 0; f < mesh->faces.size(); ++f) {
    if (!c.face_alive[f]) continue;
    const auto& face = mesh->faces[f];
    out.faces.push_back({index[std::size_t(face[0])], index[std::size_t(face[1])], index[std::size_t(face[2])]});
  }
  *mesh = std::move(out);
  summary.vertices_after = mesh->num_vertices();
  return summary;
}

}  // namespace polescan
