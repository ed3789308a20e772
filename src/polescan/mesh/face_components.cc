#include "polescan/mesh/face_components.h"

#include <unordered_map>

namespace polescan {

std::vector<int> FaceComponents(const TriangleMesh& mesh, const std::set<std::uint64_t>& cut, int* count) {
  std::unordered_map<std::uint64_t, std::vector<int>> edge_faces;
  edge_faces.reserve(mesh.faces.size() * 2);
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const auto& t = mesh.faces[std::size_t(f)];
    for (int k = 0; k < 3; ++k) edge_faces[EdgeKey(t[std::size_t(k)], t[std::size_t((k + 1) % 3)])].push_back(f);
  }
  std::vector<int> component(mesh.faces.size(), -1);
  *count = 0;
  for (int start = 0; start < mesh.num_faces(); ++start) {
    if (component[std::size_t(start)] >= 0) continue;
    std::vector<int> stack = {start};
    component[std::size_t(start)] = *count;
    while (!stack.empty()) {
      const int f = stack.back();
      stack.pop_back();
      const auto& t = mesh.faces[std::size_t(f)];
      for (int k = 0; k < 3; ++k) {
        const std::uint64_t key = EdgeKey(t[std::size_t(k)], t[std::size_t((k + 1) % 3)]);
        if (cut.count(key)) continue;
        for (int g : edge_faces.at(key)) {
          if (component[std::size_t(g)] < 0) {
            component[std::size_t(g)] = *count;
            stack.push_back(g);
          }
        }
      }
    }
    ++*count;
  }
  return component;
}

}  // namespace polescan
