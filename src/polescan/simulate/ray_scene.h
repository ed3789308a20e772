// Ray casting against triangle meshes with Embree. Thread-safe after
// construction: any number of threads may call Intersect and Occluded.
// The BVH is built single-threaded, so hits are the same at any thread count.
#pragma once

#include <memory>
#include <vector>

#include <Eigen/Core>

#include "polescan/mesh/triangle_mesh.h"

namespace polescan {

struct RayHit {
  bool hit = false;
  double distance = 0;  // along the (unit) ray direction, mm
  int face = -1;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();   // recomputed in double from the barycentrics
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // unit geometric normal of the face (outward)
};

class RayScene {
 public:
  // The mesh must outlive the scene.
  explicit RayScene(const TriangleMesh& mesh);
  ~RayScene();
  RayScene(const RayScene&) = delete;
  RayScene& operator=(const RayScene&) = delete;

  // Closest hit along origin + t * direction, t in [t_near, t_far]; direction need not be unit.
  RayHit Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_near = 0,
                   double t_far = 1e30) const;
  // Whether anything lies on the open segment origin + t * direction, t in (t_near, t_far).
  bool Occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_near, double t_far) const;
  const TriangleMesh& mesh() const { return mesh_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  const TriangleMesh& mesh_;
};

}  // namespace polescan
