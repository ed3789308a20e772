// The extraction of the screened Poisson stage (surface/poisson.cc): the
// closed surface f = iso on the finest lattice by marching tetrahedra, cut at
// the floor, simplified and projected; and the per-vertex distance to the
// samples that trimming and the report use. Internal to the surface module.
#pragma once

#include <array>
#include <optional>
#include <vector>

#include "polescan/mesh/point_cloud.h"
#include "polescan/mesh/triangle_mesh.h"
#include "polescan/surface/internal/poisson_lattice.h"
#include "polescan/surface/poisson.h"

namespace polescan {

// The closed surface of the solved levels: marching tetrahedra grown from
// the samples, the floor cut and cap when options ask and the surface reaches
// below the floor (sets out->floor_z_mm and out->floor_cut), short edges
// collapsed, vertices projected onto f = iso. InternalError when the result
// is not a closed 2-manifold; its topology in *topology.
TriangleMesh ExtractSurface(const PoissonLattice& lattice, const std::vector<LatticeLevel>& levels,
                            const PointCloud& cloud, const SurfaceOptions& options, SurfaceReport* out,
                            MeshTopology* topology);

// Per vertex: within distance_mm of some sample.
std::vector<char> NearSamples(const TriangleMesh& mesh, const PointCloud& cloud, double distance_mm);

// A face of the floor cap: its three vertices exactly on the floor.
bool OnFloor(const TriangleMesh& mesh, const std::array<int, 3>& face, double floor_z_mm);

// Area, volume, the far and bridged shares (near: per vertex, within the far
// distance of a sample), the floor contact and the lowest vertex.
void ReportAreas(const TriangleMesh& mesh, const std::vector<char>& near, std::optional<double> floor_z_mm,
                 SurfaceReport* out);

}  // namespace polescan
