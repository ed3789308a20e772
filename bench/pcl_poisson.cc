// A measured peer of polescan-poisson-mesh (not a polescan tool): PCL's
// pcl::Poisson (Kazhdan's 2006 code) on the same cloud, run by scripts/bench.
//
//   polescan-pcl-poisson CLOUD.ply MESH.ply DEPTH THREADS
#include <cstdlib>
#include <iostream>

#include <pcl/PolygonMesh.h>
#include <pcl/conversions.h>
#include <pcl/point_types.h>
#include <pcl/surface/poisson.h>

#include "polescan/mesh/mesh_io.h"
#include "polescan/mesh/point_cloud.h"

int main(int argc, char** argv) {
  if (argc != 5) {
    std::cerr << "usage: polescan-pcl-poisson CLOUD.ply MESH.ply DEPTH THREADS\n";
    return 2;
  }
  try {
    const polescan::PointCloud cloud = polescan::ReadCloudPly(argv[1]);
    if (cloud.normals.size() != cloud.size() || cloud.empty()) throw std::runtime_error("the cloud needs normals");
    pcl::PointCloud<pcl::PointNormal>::Ptr points(new pcl::PointCloud<pcl::PointNormal>);
    points->resize(cloud.size());
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      pcl::PointNormal& p = (*points)[i];
      p.x = cloud.positions[i].x();
      p.y = cloud.positions[i].y();
      p.z = cloud.positions[i].z();
      p.normal_x = cloud.normals[i].x();
      p.normal_y = cloud.normals[i].y();
      p.normal_z = cloud.normals[i].z();
    }
    pcl::Poisson<pcl::PointNormal> poisson;
    poisson.setDepth(std::atoi(argv[3]));
    poisson.setThreads(std::atoi(argv[4]));
    poisson.setInputCloud(points);
    pcl::PolygonMesh result;
    poisson.reconstruct(result);
    pcl::PointCloud<pcl::PointXYZ> vertices;
    pcl::fromPCLPointCloud2(result.cloud, vertices);
    polescan::TriangleMesh mesh;
    for (const pcl::PointXYZ& v : vertices) mesh.vertices.emplace_back(v.x, v.y, v.z);
    for (const pcl::Vertices& polygon : result.polygons) {
      for (std::size_t k = 1; k + 1 < polygon.vertices.size(); ++k) {
        mesh.faces.push_back({int(polygon.vertices[0]), int(polygon.vertices[k]), int(polygon.vertices[k + 1])});
      }
    }
    if (mesh.faces.empty()) throw std::runtime_error("pcl::Poisson returned no faces");
    polescan::WritePly(argv[2], mesh);
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "polescan-pcl-poisson: " << e.what() << "\n";
    return 1;
  }
}
