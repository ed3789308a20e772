#include "polescan/surface/sample_cloud.h"

#include <algorithm>
#include <cmath>

#include "polescan/util/error.h"
#include "polescan/util/random.h"

namespace polescan {

PointCloud SampleOrientedCloud(const TriangleMesh& surface, const CloudSampling& sampling,
                               const std::vector<char>& skip_faces) {
  Require(sampling.points > 0, "cloud sampling: points must be > 0");
  Require(sampling.noise_mm >= 0, "cloud sampling: noise_mm must be >= 0");
  Require(skip_faces.empty() || skip_faces.size() == surface.faces.size(),
          "cloud sampling: skip_faces must be empty or one per face");
  std::vector<double> cumulative(surface.faces.size());
  double total = 0;
  for (int f = 0; f < surface.num_faces(); ++f) {
    if (skip_faces.empty() || !skip_faces[std::size_t(f)]) total += surface.FaceArea(f);
    cumulative[std::size_t(f)] = total;
  }
  Require(total > 0, "cloud sampling: the surface has no area to sample");
  Random random(SeedFrom("surface/cloud", sampling.seed));
  PointCloud cloud;
  cloud.Reserve(std::size_t(sampling.points));
  for (long long n = 0; n < sampling.points; ++n) {
    const double pick = random.Uniform01() * total;
    const std::size_t f = std::size_t(std::upper_bound(cumulative.begin(), cumulative.end(), pick) - cumulative.begin());
    const auto& face = surface.faces[std::min(f, surface.faces.size() - 1)];
    // Uniform on the triangle: sqrt of one uniform for the distance from the first corner.
    const double r1 = std::sqrt(random.Uniform01()), r2 = random.Uniform01();
    const Eigen::Vector3d& a = surface.vertices[std::size_t(face[0])];
    const Eigen::Vector3d& b = surface.vertices[std::size_t(face[1])];
    const Eigen::Vector3d& c = surface.vertices[std::size_t(face[2])];
    const Eigen::Vector3d normal = (b - a).cross(c - a).normalized();
    const Eigen::Vector3d point = (1 - r1) * a + r1 * (1 - r2) * b + r1 * r2 * c + sampling.noise_mm * random.Normal() * normal;
    cloud.Add(point.cast<float>(), normal.cast<float>(), {170, 140, 120}, 0, 1.0f);
  }
  return cloud;
}

std::vector<char> UnseenBodyFaces(const TriangleMesh& mesh, const std::vector<std::uint8_t>& zones) {
  std::vector<char> unseen(mesh.faces.size(), 0);
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const auto& face = mesh.faces[std::size_t(f)];
    bool low = true, axillary = false;
    for (int k = 0; k < 3; ++k) {
      low = low && mesh.vertices[std::size_t(face[std::size_t(k)])].z() < 30.0;
      if (!zones.empty()) axillary = axillary || (zones[std::size_t(face[std::size_t(k)])] & kZoneAxillary);
    }
    unseen[std::size_t(f)] = axillary || (low && mesh.FaceNormal(f).z() < -0.5);
  }
  return unseen;
}

}  // namespace polescan
