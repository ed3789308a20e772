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
#include "polescan/util/json.h"
#include "polescan/simulate/ray_scene.h"
#include "polescan/simulate/render.h"
#include "polescan/simulate/subject.h"
#include "tests/support/solo_view.h"

namespace polescan {
namespace {

struct Errors {
  std::int64_t lit = 0, valid = 0, valid_lit = 0, valid_not_lit = 0, true_stripe = 0;
  // Valid points where the own projector does not light the surface, whose
  // estimate is a fit (none: a fit needs the own pattern's edges).
  std::int64_t fits_not_lit = 0;
  // Measurable pixels with a fit, those of them on the right stripe, and
  // those with a code.
  std::int64_t measurable_fits = 0, measurable_fits_right = 0, measurable_codes = 0;
  // Lit pixels seen within 75 degrees of the surface normal (what a
  // rangefinder can measure, as polescan-plan counts it), and those of them
  // decoded to the right stripe.
  std::int64_t measurable = 0, measurable_true_stripe = 0;
  // Over the valid lit pixels whose estimate is a sub-stripe fit (fine,
  // wide, noise): RMS, p99, how many off by more than 5 mm.
  std::int64_t fits = 0, fits_5mm = 0;
  double rms = 0, p99 = 0;
  // Over the valid lit pixels with a code (stripe or block): how many, their
  // RMS and how many off by more than 5 mm, and the whole-stripe decode's on
  // the same pixels (where it has a point).
  std::int64_t codes = 0, codes_5mm = 0, codes_whole_5mm = 0;
  double codes_rms = 0, codes_whole_rms = 0;
  // Lit pixels whose whole-stripe point lies within a stripe of the truth,
  // and of them those the decode keeps.
  std::int64_t whole_right = 0, kept = 0;
};

// `sequence_json`: a rig sequence to project instead of the rig's own.
Errors DecodeScene(const std::string& id, const TriangleMesh& mesh, bool skin, bool noise, bool sub_stripe,
                   const std::string& sequence_json = "") {
  RenderOptions render;
  render.noise = noise;
  Rig rig = LoadRig(std::string(POLESCAN_SOURCE_DIR) + "/datasets/rigs/yamauchi2007.json");
  if (!sequence_json.empty()) {
    rig.sequence = ParsePatternSequence(JsonDocument::Parse(sequence_json, "sequence.json").root());
  }
  const std::unique_ptr<testing::SoloView> v = testing::RenderSoloView(rig, id, mesh, skin, render);
  const Rangefinder& rf = v->rangefinder();
  const RenderedView& view = v->view;
  const SoloSetup& solo = v->solo;
  const RayScene& scene = *v->scene;
  const int width = rf.camera.width, height = rf.camera.height;
  const std::vector<std::uint16_t> stack = v->Stack();
  const ScanGeometry scan =
      ScanGeometryFor(rf.camera, rf.projector.lens, rf.camera_from_projector, rig.sequence.axes[0].axis);
  SpaceCodeOptions options, whole_options;
  options.sub_stripe = sub_stripe;
  whole_options.sub_stripe = false;
  const SpaceCodeResult decoded = DecodeSpaceCode(stack.data(), width, height, rig.sequence, 255.0, {scan}, options);
  const SpaceCodeResult whole = DecodeSpaceCode(stack.data(), width, height, rig.sequence, 255.0, {scan}, whole_options);
  const double stripe = rig.sequence.axes[0].stripe_width_px;
  auto depth_error = [&](const SpaceCodeResult& r, std::size_t i, int u, int v_row) {
    const LightPlane plane = ProjectorLightPlane(rf.projector.lens, rf.camera_from_projector, false, r.coordinate[0][i]);
    const auto point = IntersectRayPlane(rf.camera.PixelToRay(Eigen::Vector2d(u, v_row)), plane);
    return point ? point->z() - view.truth.depth_mm[i] : 1e9;
  };
  Errors e;
  std::vector<double> abs_errors;
  double sum2 = 0, codes_sum2 = 0, codes_whole_sum2 = 0;
  for (int v_row = 0; v_row < height; ++v_row) {
    for (int u = 0; u < width; ++u) {
      const std::size_t i = std::size_t(v_row) * width + u;
      const bool lit = view.truth.flags[i] & kTruthLit;
      e.lit += lit;
      bool measurable = false;
      if (lit) {
        const Eigen::Vector3d ray = solo.camera.world_from_camera.rotation * rf.camera.PixelToRay(Eigen::Vector2d(u, v_row));
        const RayHit hit = scene.Intersect(solo.camera.world_from_camera.translation, ray);
        measurable = hit.hit && std::abs(hit.normal.dot(ray.normalized())) >= std::cos(75 * M_PI / 180);
        e.measurable += measurable;
        if (whole.mask[i] == kRangeValid && std::abs(whole.coordinate[0][i] - view.truth.projector_v[i]) <= stripe) {
          ++e.whole_right;
          e.kept += decoded.mask[i] == kRangeValid;
        }
      }
      if (decoded.mask[i] != kRangeValid) continue;
      ++e.valid;
      const bool fit = !sub_stripe || decoded.estimate[i] <= std::uint8_t(RangeEstimate::kNoiseFit);
      if (!lit) {
        ++e.valid_not_lit;
        e.fits_not_lit += fit;
        continue;
      }
      ++e.valid_lit;
      // The right stripe: within half a stripe of the true coordinate (a
      // sub-stripe coordinate near a boundary may round to the neighbour).
      const bool right = std::abs(decoded.coordinate[0][i] - view.truth.projector_v[i]) < 0.5 * stripe;
      e.true_stripe += right;
      e.measurable_true_stripe += right && measurable;
      e.measurable_fits += fit && measurable;
      e.measurable_fits_right += fit && measurable && right;
      e.measurable_codes += !fit && measurable;
      const double error = depth_error(decoded, i, u, v_row);
      if (fit) {
        ++e.fits;
        sum2 += error * error;
        abs_errors.push_back(std::abs(error));
        e.fits_5mm += std::abs(error) > 5;
        continue;
      }
      ++e.codes;
      codes_sum2 += std::min(1e4, error * error);
      e.codes_5mm += std::abs(error) > 5;
      const double whole_error = whole.mask[i] == kRangeValid ? depth_error(whole, i, u, v_row) : 1e9;
      codes_whole_sum2 += std::min(1e4, whole_error * whole_error);
      e.codes_whole_5mm += std::abs(whole_error) > 5;
    }
  }
  std::sort(abs_errors.begin(), abs_errors.end());
  double s2 = 0;
  for (double x : abs_errors) s2 += x < 1e8 ? x * x : 0;
  e.rms = std::sqrt(s2 / std::max<std::size_t>(1, abs_errors.size()));
  if (!abs_errors.empty()) e.p99 = abs_errors[std::size_t(0.99 * double(abs_errors.size() - 1))];
  e.codes_rms = std::sqrt(codes_sum2 / double(std::max<std::int64_t>(1, e.codes)));
  e.codes_whole_rms = std::sqrt(codes_whole_sum2 / double(std::max<std::int64_t>(1, e.codes)));
  std::printf("%s %s noise %s, %s%s: lit %lld, valid %lld (%.1f%% of lit), valid but not lit %lld; %lld fits: RMS "
              "%.3f mm, p99 %.3f mm, > 5 mm %lld; %lld codes: RMS %.2f mm, > 5 mm %lld (whole-stripe there: RMS "
              "%.2f mm, > 5 mm %lld); true stripe %.4f%% of lit (%.4f%% within 75 degrees); keeps %.2f%% of the "
              "%lld lit pixels the whole-stripe decode gets within a stripe\n",
              id.c_str(), skin ? "skin" : "matte", noise ? "on" : "off", sub_stripe ? "sub-stripe" : "whole-stripe",
              sequence_json.empty() ? "" : " (its own sequence)", (long long)e.lit, (long long)e.valid,
              100.0 * e.valid_lit / std::max<std::int64_t>(1, e.lit), (long long)e.valid_not_lit, (long long)e.fits,
              e.rms, e.p99, (long long)e.fits_5mm, (long long)e.codes, e.codes_rms, (long long)e.codes_5mm,
              e.codes_whole_rms, (long long)e.codes_whole_5mm, 100.0 * e.true_stripe / std::max<std::int64_t>(1, e.lit),
              100.0 * e.measurable_true_stripe / std::max<std::int64_t>(1, e.measurable),
              100.0 * double(e.kept) / double(std::max<std::int64_t>(1, e.whole_right)), (long long)e.whole_right);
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
// about 2 mm RMS; the sub-stripe fits must stay under the issue's 0.5 mm
// with margin, with at most 0.1% of points off by more than 5 mm, and never
// a fit where the projector does not light the surface. Where the fits fail
// and a pixel falls back to a code, the codes are no worse than the
// whole-stripe decode on the same pixels, and the decode keeps 99% of the
// lit pixels the whole-stripe decode gets within a stripe. (Codes can
// appear where nothing is lit: the lens's glare around the torso lifts the
// dark background just past min_contrast, and 19 of its pixels there read
// codes their neighbours support, 0.02% of the points.)
void ExpectFallbacksNoWorse(const Errors& e) {
  EXPECT_GE(e.kept, e.whole_right * 99 / 100);
  EXPECT_LE(e.codes_rms, e.codes_whole_rms);
  EXPECT_LE(e.codes_5mm, e.codes_whole_5mm);
  EXPECT_EQ(e.fits_not_lit, 0);
  EXPECT_LE(e.valid_not_lit, e.valid / 2000);
}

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
      EXPECT_LE(e.fits_5mm, e.fits / 1000);
      ExpectFallbacksNoWorse(e);
    }
  }
  const Errors body = DecodeScene("P1-3", Torso(), true, true, true);
  EXPECT_LE(body.rms, 0.4);
  EXPECT_GE(body.valid_lit, body.lit * 97 / 100);
  EXPECT_LE(body.fits_5mm, body.fits / 1000);
  ExpectFallbacksNoWorse(body);
}

// A sequence without inverse patterns whose finest bit is not projected (10
// bits of the paper's code, bit 0 left out: 9 bits of stripes twice as
// wide, thresholds from white and black): at least 99% of the lit pixels of
// the wall and of the torso keep a point. Without inverses the fits are
// noisier (a threshold halfway between white and black rather than the
// inverse's crossing: on the torso 0.61 mm RMS against 0.39 with inverses).
TEST(DecodeAccuracy, NoInversesAndADroppedFinestBit) {
  std::string frames = R"({"role":"white"},{"role":"black"})";
  for (int bit = 9; bit >= 1; --bit) frames += R"(,{"role":"gray_code","axis":"v","bit":)" + std::to_string(bit) + "}";
  const std::string sequence = R"({"axes":[{"axis":"v","code_bits":10}],"frames":[)" + frames + "]}";
  const Rig rig = LoadRig(std::string(POLESCAN_SOURCE_DIR) + "/datasets/rigs/yamauchi2007.json");
  for (const auto& [name, mesh] : {std::pair<const char*, TriangleMesh>{"wall", WallAt(rig, "P1-2", 1000)},
                                   {"torso", Torso()}}) {
    const Errors e = DecodeScene(name == std::string("wall") ? "P1-2" : "P1-3", mesh, true, true, true, sequence);
    EXPECT_GE(e.valid_lit, e.lit * 99 / 100) << name;
    EXPECT_EQ(e.fits_not_lit, 0) << name;
    EXPECT_LE(e.valid_not_lit, e.valid / 2000) << name;
    EXPECT_LE(e.rms, 0.8) << name;
    EXPECT_LE(e.fits_5mm, e.fits / 500) << name;
  }
}

// Noise off (default blur): the right stripe (within half a stripe of the
// truth) at 99.9% of lit pixels of the wall; on the ellipsoid, of its lit
// pixels seen within 75 degrees of the normal, 99.9% have a fit on the right
// stripe or a code (beyond, at the silhouette, pixels span several stripes).
TEST(DecodeAccuracy, NoiseOffRightStripe) {
  const Rig rig = LoadRig(std::string(POLESCAN_SOURCE_DIR) + "/datasets/rigs/yamauchi2007.json");
  const Errors wall = DecodeScene("P1-2", WallAt(rig, "P1-2", 1000), true, false, true);
  EXPECT_GE(double(wall.true_stripe), 0.999 * double(wall.lit));
  const Errors body = DecodeScene("P1-3", Torso(), true, false, true);
  EXPECT_GE(double(body.measurable_fits_right), 0.999 * double(body.measurable_fits));
  EXPECT_GE(double(body.measurable_fits + body.measurable_codes), 0.999 * double(body.measurable));
  EXPECT_EQ(body.fits_not_lit, 0);
}

}  // namespace
}  // namespace polescan
