// Pictures of a mesh: orthographic views from the front, left, back and
// right side (the subject faces +X), side by side, each face in its own
// colour shaded by its angle to the view, on white; written as PNG.
//
//   std::vector<Rgb> colours(mesh.num_faces(), Rgb{200, 200, 200});
//   WriteMeshViewsPng("views.png", mesh, colours);
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "polescan/mesh/triangle_mesh.h"

namespace polescan {

using Rgb = std::array<std::uint8_t, 3>;

// `face_colours` holds one colour per face; pixel_mm is the pixel size.
void WriteMeshViewsPng(const std::string& path, const TriangleMesh& mesh, const std::vector<Rgb>& face_colours,
                       double pixel_mm = 2.5);

}  // namespace polescan
