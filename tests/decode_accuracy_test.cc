// Sub-stripe decoding against the simulator's truth: per-pixel depth error of
// single rangefinders of the paper's rig at about 1 m, default noise and blur.
#include <algorithm>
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

struct Errors {
  std::int64_t lit = 0, valid = 0, valid_lit = 0, wrong_5mm = 0, valid_not_lit = 0, true_stripe = 0;
  // Lit pixels seen within 75 degrees of the surface normal (what a
  // rangefinder can measure, as polescan-plan counts it), and those of them
  // decoded to the right stripe.
  std::int64_t measurable = 0, measurable_true_stripe = 0;
  double rms = 0, p99 = 0;
};

Errors DecodeScene(const std::string& id, const TriangleMesh& mesh, bool skin, bool noise, bool sub_stripe) {
  RenderOptions render;
  render.noise = noise;
  const std::unique_ptr<testing::SoloView> v = testing::RenderSoloView("yamauchi2007", id, mesh, skin, render);
  const Rig& rig = v->rig;
  const Rangefinder& rf = v->rangefinder();
  const RenderedView& view = v->view;
  const SoloSetup& solo = v->solo;
  const RayScene& scene = *v->scene;
  const int width = rf.camera.width, height = rf.camera.height;
  const std::vector<std::uint16_t> stack = v->Stack();
  const ScanGeometry scan =
      ScanGeometryFor(rf.camera, rf.projector.lens, rf.camera_from_projector, rig.sequence.axes[0].axis);
  SpaceCodeOptions options;
  options.sub_stripe = sub_stripe;
  const SpaceCodeResult decoded =
      DecodeSpaceCode(stack.data(), width, height, rig.sequence, 255.0, {scan}, options);
  Errors e;
  std::vector<double> abs_errors;
  double sum2 = 0;
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const std::size_t i = std::size_t(v) * width + u;
      const bool lit = view.truth.flags[i] & kTruthLit;
      e.lit += lit;
      bool measurable = false;
      if (lit) {
        const Eigen::Vector3d ray = solo.camera.world_from_camera.rotation * rf.camera.PixelToRay(Eigen::Vector2d(u, v));
        const RayHit hit = scene.Intersect(solo.camera.world_from_camera.translation, ray);
        measurable = hit.hit && std::abs(hit.normal.dot(ray.normalized())) >= std::cos(75 * M_PI / 180);
        e.measurable += measurable;
      }
      if (decoded.mask[i] != kDecodeValid) continue;
      ++e.valid;
      if (!lit) {
        ++e.valid_not_lit;
        continue;
      }
      ++e.valid_lit;
      // The right stripe: within half a stripe of the true coordinate (a
      // sub-stripe coordinate near a boundary may round to the neighbour).
      const bool right = std::abs(decoded.coordinate[0][i] - view.truth.projector_v[i]) <
                         0.5 * rig.sequence.axes[0].stripe_width_px;
      e.true_stripe += right;
      e.measurable_true_stripe += right && measurable;
      const LightPlane plane = ProjectorLightPlane(rf.projector.lens, rf.camera_from_projector, false,
                                                   decoded.coordinate[0][i]);
      const auto point = IntersectRayPlane(rf.camera.PixelToRay(Eigen::Vector2d(u, v)), plane);
      const double error = point ? point->z() - view.truth.depth_mm[i] : 1e9;
      sum2 += error * error;
      abs_errors.push_back(std::abs(error));
      e.wrong_5mm += std::abs(error) > 5;
    }
  }
  std::sort(abs_errors.begin(), abs_errors.end());
  const std::vector<double> kept(abs_errors.begin(), abs_errors.end());
  double s2 = 0;
  for (double x : kept) s2 += x < 1e8 ? x * x : 0;
  e.rms = std::sqrt(s2 / std::max<std::size_t>(1, kept.size()));
  if (!kept.empty()) e.p99 = kept[std::size_t(0.99 * double(kept.size() - 1))];
  std::printf("%s %s%s noise %s, %s: lit %lld, valid %lld (%.1f%% of lit), RMS %.3f mm, p99 %.3f mm, > 5 mm %lld, "
              "valid but not lit %lld, true stripe %.4f%% of lit (%.4f%% within 75 degrees); reasons low-contrast %lld impossible %lld unreliable %lld inconsistent %lld\n",
              id.c_str(), skin ? "skin" : "matte", "", noise ? "on" : "off", sub_stripe ? "sub-stripe" : "whole-stripe",
              (long long)e.lit, (long long)e.valid, 100.0 * e.valid_lit / std::max<std::int64_t>(1, e.lit), e.rms, e.p99,
              (long long)e.wrong_5mm, (long long)e.valid_not_lit, 100.0 * e.true_stripe / std::max<std::int64_t>(1, e.lit),
              100.0 * e.measurable_true_stripe / std::max<std::int64_t>(1, e.measurable), (long long)decoded.reason_count[1],
              (long long)decoded.reason_count[3], (long long)decoded.reason_count[4], (long long)decoded.reason_count[5]);
  return e;
}

TriangleMesh WallAt(const Rig& rig, const std::string& id, double distance) {
  const Rangefinder& rf = rig.rangefinders[std::size_t(rig.FindRangefinder(id))];
  return MakeSlab(rf.world_from_camera * Rigid3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, distance)), 1500,
                  1500, 30);
}

const TriangleMesh& Torso() {
  static const TriangleMesh mesh = MakeEllipsoid(160, 220, 450, Eigen::Vector3d(0, 0, 1150));
  return mesh;
}

// Default noise and blur, a wall 1 m in front of two rangefinders (matte and
// skin) and a torso-sized skin ellipsoid: the whole-stripe baseline gives
// about 1.75 mm RMS; the sub-stripe decode must stay under the issue's
// 0.5 mm with margin, with at most 0.1% of points off by more than 5 mm, and
// never a point where the projector does not light the surface.
TEST(DecodeAccuracy, SubStripeAtOneMetre) {
  const Rig rig = LoadRig(std::string(POLESCAN_SOURCE_DIR) + "/datasets/rigs/yamauchi2007.json");
  for (const char* id : {"P1-2", "P2-3"}) {
    for (bool skin : {false, true}) {
      const Errors plain = DecodeScene(id, WallAt(rig, id, 1000), skin, true, false);
      EXPECT_GT(plain.rms, 1.5);
      const Errors e = DecodeScene(id, WallAt(rig, id, 1000), skin, true, true);
      EXPECT_LE(e.rms, 0.3);
      EXPECT_GE(e.valid_lit, e.lit * 99 / 100);
      EXPECT_EQ(e.valid_not_lit, 0);
      EXPECT_LE(e.wrong_5mm, e.valid / 1000);
    }
  }
  const Errors body = DecodeScene("P1-3", Torso(), true, true, true);
  EXPECT_LE(body.rms, 0.4);
  EXPECT_GE(body.valid_lit, body.lit * 97 / 100);
  EXPECT_EQ(body.valid_not_lit, 0);
  EXPECT_LE(body.wrong_5mm, body.valid / 1000);
}

// Noise off (default blur): the right stripe (within half a stripe of the
// truth) at 99.9% of lit pixels of the wall, and of the ellipsoid's lit pixels
// seen within 75 degrees of the normal (beyond, at the silhouette, pixels span
// several stripes and are masked rather than guessed).
TEST(DecodeAccuracy, NoiseOffRightStripe) {
  const Rig rig = LoadRig(std::string(POLESCAN_SOURCE_DIR) + "/datasets/rigs/yamauchi2007.json");
  const Errors wall = DecodeScene("P1-2", WallAt(rig, "P1-2", 1000), true, false, true);
  EXPECT_GE(double(wall.true_stripe), 0.999 * double(wall.lit));
  const Errors body = DecodeScene("P1-3", Torso(), true, false, true);
  EXPECT_GE(double(body.measurable_true_stripe), 0.999 * double(body.measurable));
  EXPECT_EQ(body.valid_not_lit, 0);
}

}  // namespace
}  // namespace polescan
