#include "polescan/simulate/mesh_views.h"

#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "polescan/simulate/ray_scene.h"
#include "polescan/util/atomic_file.h"
#include "polescan/util/error.h"

namespace polescan {

void WriteMeshViewsPng(const std::string& path, const TriangleMesh& body, const std::vector<Rgb>& face_colours,
                       double pixel_mm) {
  if (face_colours.size() != body.faces.size()) throw InternalError(path + ": one colour per face expected");
  const RayScene scene(body);
  const Eigen::Vector3d lo = body.Min(), hi = body.Max();
  const double margin = 20;
  const int height = int(std::ceil((hi.z() - lo.z() + 2 * margin) / pixel_mm));
  // Views: looking along -X (the front), -Y (the left side), +X (the back), +Y (the right side).
  const Eigen::Vector3d directions[4] = {-Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(),
                                         Eigen::Vector3d::UnitY()};
  std::vector<cv::Mat> views;
  for (const Eigen::Vector3d& d : directions) {
    const Eigen::Vector3d right = d.cross(Eigen::Vector3d::UnitZ()) * -1.0;  // image x axis, seen by the viewer
    double r0 = 1e300, r1 = -1e300;
    for (const auto& v : body.vertices) {
      r0 = std::min(r0, v.dot(right));
      r1 = std::max(r1, v.dot(right));
    }
    const int width = int(std::ceil((r1 - r0 + 2 * margin) / pixel_mm));
    cv::Mat image(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        const double s = r0 - margin + (x + 0.5) * pixel_mm, z = hi.z() + margin - (y + 0.5) * pixel_mm;
        const Eigen::Vector3d origin = right * s + Eigen::Vector3d(0, 0, z) - d * 3000.0;  // meshes within 3 m of the origin
        const RayHit hit = scene.Intersect(origin, d);
        if (!hit.hit) continue;
        const Rgb& rgb = face_colours[std::size_t(hit.face)];
        const double shade = 0.35 + 0.65 * std::abs(hit.normal.dot(d));
        const cv::Vec3d bgr(rgb[2], rgb[1], rgb[0]);
        image.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uchar>(bgr[0] * shade), cv::saturate_cast<uchar>(bgr[1] * shade),
                                              cv::saturate_cast<uchar>(bgr[2] * shade));
      }
    }
    views.push_back(image);
  }
  cv::Mat all;
  cv::hconcat(views, all);
  std::vector<uchar> png;
  if (!cv::imencode(".png", all, png)) throw InternalError(path + ": PNG encoding failed");
  WriteFileAtomically(path, std::string(png.begin(), png.end()));
}

}  // namespace polescan
