// Reading and writing triangle meshes. PLY (ASCII and binary, either byte
// order; vertex x y z as float or double; faces as lists, polygons split
// into fans) and Wavefront OBJ (v and f records; polygons split into fans;
// texture and normal indices ignored). Written PLY is binary little-endian.
#pragma once

#include <string>
#include <vector>

#include "polescan/mesh/triangle_mesh.h"

namespace polescan {

// By extension (.ply, .obj, case-insensitive). Errors name the file and the
// line or header element: "body.obj: line 12: face index 900 out of range".
TriangleMesh ReadMesh(const std::string& path);
TriangleMesh ReadPly(const std::string& path);
TriangleMesh ReadObj(const std::string& path);

// The text of the header's comment lines (after "comment "), in order; the
// body is not read.
std::vector<std::string> ReadPlyComments(const std::string& path);

struct PlyWriteOptions {
  // Per-vertex int "label", uchar "zone", uint "curves" and uchar "support"
  // properties, each when the mesh has it.
  bool write_labels = true;
  std::string comment;          // one "comment" header line (provenance), may be empty
};
// Binary little-endian PLY, written atomically (temporary name, then rename).
// Vertices as float64 x y z; faces as uchar-count int-index lists.
void WritePly(const std::string& path, const TriangleMesh& mesh, const PlyWriteOptions& options = {});

}  // namespace polescan
