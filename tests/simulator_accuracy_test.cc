// The simulator's defaults are tuned so that a plain whole-stripe decode of
// one rangefinder of the paper's rig gives about the paper's error: 2 mm at
// 1 m (Yamauchi et al. 2007, section 2.1). This renders a matte board 1 m in
// front of a rangefinder with default noise and blur, decodes it the plain
// way, triangulates, and compares with the true depth.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "polescan/decode/space_code.h"
#include "polescan/geometry/triangulation.h"
#include "polescan/mesh/primitives.h"
#include "polescan/rig/rig.h"
#include "polescan/simulate/ray_scene.h"
#include "polescan/simulate/render.h"
#include "polescan/simulate/subject.h"
#include "tests/support/solo_view.h"

namespace polescan {
namespace {

// A wall whose front face lies `distance_mm` in front of the camera, square to its axis.
TriangleMesh WallInFrontOf(const Rigid3d& world_from_camera, double distance_mm) {
  return MakeSlab(world_from_camera * Rigid3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, distance_mm)), 1500,
                  1500, 30);
}

struct DepthError {
  double rms = 0, mean_abs = 0, p99 = 0;
  std::int64_t count = 0;
};

DepthError WholeStripeErrorAtOneMetre(const std::string& rangefinder_id, bool skin) {
  const Rig rig = LoadRig(std::string(POLESCAN_SOURCE_DIR) + "/datasets/rigs/yamauchi2007.json");
  const Rangefinder& nominal = rig.rangefinders[std::size_t(rig.FindRangefinder(rangefinder_id))];
  const std::unique_ptr<testing::SoloView> v = testing::RenderSoloView(
      "yamauchi2007", rangefinder_id, WallInFrontOf(nominal.world_from_camera, 1000), skin, RenderOptions());
  const Rangefinder& rf = v->rangefinder();
  const RenderedView& view = v->view;
  const int width = rf.camera.width, height = rf.camera.height;
  const std::vector<std::uint16_t> stack = v->Stack();
  SpaceCodeOptions whole_stripe;
  whole_stripe.sub_stripe = false;
  const SpaceCodeResult decoded = DecodeSpaceCode(
      stack.data(), width, height, rig.sequence, 255.0,
      {ScanGeometryFor(rf.camera, rf.projector.lens, rf.camera_from_projector, rig.sequence.axes[0].axis)}, whole_stripe);
  std::vector<double> errors;
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const std::size_t i = std::size_t(v) * width + u;
      if (decoded.mask[i] != kRangeValid || !(view.truth.flags[i] & kTruthLit)) continue;
      const LightPlane plane = ProjectorLightPlane(rf.projector.lens, rf.camera_from_projector, false,
                                                   decoded.coordinate[0][i]);
      const auto point = IntersectRayPlane(rf.camera.PixelToRay(Eigen::Vector2d(u, v)), plane);
      if (!point) continue;
      errors.push_back(point->z() - view.truth.depth_mm[i]);
    }
  }
  DepthError e;
  e.count = std::int64_t(errors.size());
  double sum2 = 0, sum_abs = 0;
  for (double x : errors) {
    sum2 += x * x;
    sum_abs += std::abs(x);
  }
  e.rms = std::sqrt(sum2 / std::max<std::size_t>(1, errors.size()));
  e.mean_abs = sum_abs / std::max<std::size_t>(1, errors.size());
  std::vector<double> abs_errors;
  for (double x : errors) abs_errors.push_back(std::abs(x));
  std::sort(abs_errors.begin(), abs_errors.end());
  if (!abs_errors.empty()) e.p99 = abs_errors[std::size_t(0.99 * (abs_errors.size() - 1))];
  return e;
}

TEST(SimulatorAccuracy, WholeStripeDecodeGivesAboutThePapersTwoMillimetresAtOneMetre) {
  for (const char* id : {"P1-2", "P2-3"}) {
    for (bool skin : {false, true}) {
      const DepthError e = WholeStripeErrorAtOneMetre(id, skin);
      std::printf("%s, %s wall at 1 m, default noise: whole-stripe depth error RMS %.2f mm, mean |e| %.2f mm, "
                  "p99 %.2f mm over %lld pixels\n",
                  id, skin ? "skin" : "matte", e.rms, e.mean_abs, e.p99, (long long)e.count);
      EXPECT_GT(e.count, 150000);
      // "About 2 mm": the paper's figure, within the spread of what "about" can mean.
      EXPECT_GT(e.rms, 1.5);
      EXPECT_LT(e.rms, 2.5);
    }
  }
}

}  // namespace
}  // namespace polescan
