// Oriented, coloured point clouds in millimetres: what polescan-fuse writes
// and polescan-poisson-mesh reads (format/cloud.md).
//
//   PointCloud cloud;
//   cloud.Add(position, normal, {200, 150, 120}, /*view*/ 3, /*quality*/ 0.8f);
//   WriteCloudPly("work/S001/cloud.ply", cloud, "polescan-fuse 0.5.0");
//   const PointCloud back = ReadCloudPly("work/S001/cloud.ply");
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace polescan {

struct PointCloud {
  std::vector<Eigen::Vector3f> positions;  // mm
  std::vector<Eigen::Vector3f> normals;    // unit, outward (towards the capturing camera); empty: none
  std::vector<std::array<std::uint8_t, 3>> colors;  // empty: none
  std::vector<std::uint8_t> views;         // index of the capturing rangefinder; empty: none
  std::vector<float> quality;              // confidence in [0, 1]; empty: none

  std::size_t size() const { return positions.size(); }
  bool empty() const { return positions.empty(); }
  void Reserve(std::size_t n);
  void Add(const Eigen::Vector3f& position, const Eigen::Vector3f& normal, const std::array<std::uint8_t, 3>& color,
           std::uint8_t view, float quality_value);
  // Every attribute either empty or as long as positions; "" when so, else the reason.
  std::string Validate() const;
};

// Binary little-endian PLY, written atomically: float x y z, and those
// attributes the cloud has: float nx ny nz, uchar red green blue, uchar view,
// float quality. The same cloud gives the same bytes.
void WriteCloudPly(const std::string& path, const PointCloud& cloud, const std::string& comment = "");

// Any PLY with vertex x y z (float or double, ASCII or binary) and, when
// present, nx ny nz, red green blue, view, quality (other properties and
// elements are skipped). Errors name the file and the element.
PointCloud ReadCloudPly(const std::string& path);

}  // namespace polescan
