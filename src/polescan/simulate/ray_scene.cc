#include "polescan/simulate/ray_scene.h"

#include <embree3/rtcore.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <limits>

#include "polescan/util/error.h"

namespace polescan {

namespace {

// An Embree ray from origin along the unit direction, t in [t_near, t_far] mm.
RTCRay MakeRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& unit_direction, double t_near, double t_far) {
  RTCRay ray;
  ray.org_x = float(origin.x());
  ray.org_y = float(origin.y());
  ray.org_z = float(origin.z());
  ray.dir_x = float(unit_direction.x());
  ray.dir_y = float(unit_direction.y());
  ray.dir_z = float(unit_direction.z());
  ray.tnear = float(t_near);
  ray.tfar = t_far >= 1e30 ? std::numeric_limits<float>::infinity() : float(t_far);
  ray.mask = 0xffffffffu;
  ray.flags = 0;
  ray.time = 0;
  return ray;
}

}  // namespace

struct RayScene::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
};

RayScene::RayScene(const TriangleMesh& mesh) : impl_(std::make_unique<Impl>()), mesh_(mesh) {
  if (mesh.faces.empty()) throw InputError("ray scene: the mesh has no faces");
  impl_->device = rtcNewDevice(nullptr);
  if (!impl_->device) throw InternalError("Embree: cannot create a device");
  impl_->scene = rtcNewScene(impl_->device);
  rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry geometry = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                               3 * sizeof(float), mesh.vertices.size()));
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    for (int k = 0; k < 3; ++k) vertices[3 * i + k] = float(mesh.vertices[i][k]);
  }
  auto* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                 3 * sizeof(unsigned), mesh.faces.size()));
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    for (int k = 0; k < 3; ++k) indices[3 * f + k] = unsigned(mesh.faces[f][k]);
  }
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(impl_->scene, geometry);
  rtcReleaseGeometry(geometry);
  // The BVH is built by one thread (a TBB arena of one): the same tree at any
  // thread count, so rays grazing an edge shared by two triangles hit the same
  // one whatever --threads says. (Embree's "threads=1" device option would also
  // do it, but it caps the whole process's TBB pool, rendering included.)
  tbb::task_arena single_thread(1);
  single_thread.execute([&] { rtcCommitScene(impl_->scene); });
  if (rtcGetDeviceError(impl_->device) != RTC_ERROR_NONE) throw InternalError("Embree: scene build failed");
}

RayScene::~RayScene() {
  if (impl_->scene) rtcReleaseScene(impl_->scene);
  if (impl_->device) rtcReleaseDevice(impl_->device);
}

RayHit RayScene::Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_near,
                           double t_far) const {
  const double length = direction.norm();
  const Eigen::Vector3d d = direction / length;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  rh.ray = MakeRay(origin, d, t_near * length, t_far >= 1e30 ? t_far : t_far * length);
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &context, &rh);
  RayHit hit;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return hit;
  hit.hit = true;
  hit.face = int(rh.hit.primID);
  const auto& f = mesh_.faces[std::size_t(hit.face)];
  const Eigen::Vector3d& a = mesh_.vertices[std::size_t(f[0])];
  const Eigen::Vector3d& b = mesh_.vertices[std::size_t(f[1])];
  const Eigen::Vector3d& c = mesh_.vertices[std::size_t(f[2])];
  // Exact point on the triangle's plane along the ray, in double.
  const Eigen::Vector3d n = (b - a).cross(c - a);
  hit.normal = n.normalized();
  const double denominator = n.dot(d);
  if (std::abs(denominator) > 1e-12) {
    hit.distance = n.dot(a - origin) / denominator;
  } else {
    hit.distance = double(rh.ray.tfar);
  }
  hit.point = origin + hit.distance * d;
  return hit;
}

bool RayScene::Occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_near,
                        double t_far) const {
  const double length = direction.norm();
  const Eigen::Vector3d d = direction / length;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay ray = MakeRay(origin, d, t_near * length, t_far * length);
  rtcOccluded1(impl_->scene, &context, &ray);
  return ray.tfar < 0;  // Embree sets tfar to -inf on a hit
}

}  // namespace polescan
