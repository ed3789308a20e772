// Faces of a mesh grouped into the pieces a set of cut edges separates them
// into (edge-connected faces, never across a cut edge).
//
//   std::set<std::uint64_t> cut = {EdgeKey(a, b), EdgeKey(b, c), ...};
//   int pieces = 0;
//   const std::vector<int> piece = FaceComponents(mesh, cut, &pieces);  // per face, 0..pieces-1
#pragma once

#include <cstdint>
#include <set>
#include <utility>
#include <vector>

#include "polescan/mesh/triangle_mesh.h"

namespace polescan {

// An undirected edge's key: the two vertex indices, smaller first.
inline std::uint64_t EdgeKey(int a, int b) {
  if (a > b) std::swap(a, b);
  return (std::uint64_t(std::uint32_t(a)) << 32) | std::uint32_t(b);
}

// Per face its piece, numbered in order of each piece's lowest face; *count
// receives the number of pieces.
std::vector<int> FaceComponents(const TriangleMesh& mesh, const std::set<std::uint64_t>& cut, int* count);

}  // namespace polescan
