#include "polescan/simulate/render.h"

#include <cmath>

#include <gtest/gtest.h>

#include "polescan/mesh/primitives.h"
#include "polescan/rig/rig.h"
#include "polescan/simulate/ray_scene.h"
#include "polescan/simulate/subject.h"
#include "tests/support/solo_view.h"

namespace polescan {
namespace {

const std::string kRigs = std::string(POLESCAN_SOURCE_DIR) + "/datasets/rigs/";

TEST(BlurredPattern, MatchesNumericConvolutionOfTheHardPattern) {
  const Rig rig = LoadRig(kRigs + "yamauchi2007.json");
  const PatternSequence& s = rig.sequence;
  const ProjectorModel& projector = rig.rangefinders[0].projector;
  for (int bit : {0, 1, 4, 9}) {
    for (bool inverse : {false, true}) {
      const FrameSpec& frame = s.frames[std::size_t(s.FindCodeFrame(PatternAxis::kV, bit, inverse))];
      for (double sigma : {0.05, 0.6, 2.5}) {
        for (double c = -3.3; c < 1030; c += 7.77) {
          // Numeric: integrate the hard pattern against a Gaussian.
          double sum = 0, weights = 0;
          for (int k = -4000; k <= 4000; ++k) {
            const double y = c + k * sigma * 6e-3 / 4;
            const double w = std::exp(-0.5 * std::pow((y - c) / sigma, 2));
            sum += w * BlurredPattern(frame, s, projector, y, 1e-9);
            weights += w;
          }
          EXPECT_NEAR(BlurredPattern(frame, s, projector, c, sigma), sum / weights, 2e-3)
              << "bit " << bit << " inverse " << inverse << " sigma " << sigma << " c " << c;
        }
      }
      // Hard pattern: stripe s lit where bit `bit` of gray(s) is 1 (0 outside the field).
      for (int stripe = 0; stripe < 1024; stripe += 13) {
        const int expected = (((stripe ^ (stripe >> 1)) >> bit) & 1) ^ int(inverse);
        EXPECT_EQ(BlurredPattern(frame, s, projector, stripe, 1e-9), expected);
      }
      EXPECT_EQ(BlurredPattern(frame, s, projector, -2.0, 1e-9), 0.0);
      EXPECT_EQ(BlurredPattern(frame, s, projector, 1025.0, 1e-9), 0.0);
    }
  }
}

// Decodes one pixel's stack the plain way: bit = pattern > inverse, Gray to binary.
int PlainDecode(const std::vector<ImageU16>& frames, const PatternSequence& s, std::size_t pixel) {
  const AxisCoding& a = s.axes[0];
  int gray = 0;
  for (int bit = 0; bit < a.code_bits; ++bit) {
    const int plain = s.FindCodeFrame(a.axis, bit, false), inverse = s.FindCodeFrame(a.axis, bit, true);
    if (frames[std::size_t(plain)].data[pixel] > frames[std::size_t(inverse)].data[pixel]) gray |= 1 << bit;
  }
  int binary = gray;
  for (int shift = 1; shift < a.code_bits; shift <<= 1) binary ^= binary >> shift;
  return binary;
}

struct DecodeCount {
  std::int64_t lit = 0, correct = 0, ties = 0;
  // The same among pixels whose surface is seen within kMeasurableViewDeg of
  // its normal (what polescan-plan counts as measurable; beyond, at the
  // silhouette, one pixel's footprint spans several of the finest stripes).
  std::int64_t measurable = 0, measurable_correct = 0;
};
constexpr double kMeasurableViewDeg = 75;

// Renders P1-3 of the paper's rig looking at a skin ellipsoid (a torso-sized
// blob at about 1 m), noise off, and counts lit, uninterfered pixels whose
// plain decode gives the true stripe.
DecodeCount NoiseFreeDecode(int bit_depth, bool optical_blur) {
  RenderOptions options;
  options.noise = false;
  if (!optical_blur) {
    options.blur.projector_blur_px = 0;
    options.blur.slit_blur_px = 0;
    options.blur.camera_psf_px = 0;
    options.blur.aperture_mm = 0;
  }
  const std::unique_ptr<testing::SoloView> v = testing::RenderSoloView(
      "yamauchi2007", "P1-3", MakeEllipsoid(160, 220, 450, Eigen::Vector3d(0, 0, 1150)), true, options, 1, bit_depth);
  const Rig& rig = v->rig;
  const RenderedView& view = v->view;
  const SoloSetup& solo = v->solo;
  const RayScene& scene = *v->scene;
  DecodeCount count;
  for (std::size_t i = 0; i < view.truth.flags.size(); ++i) {
    if (!(view.truth.flags[i] & kTruthLit) || (view.truth.flags[i] & kTruthInterfered)) continue;
    ++count.lit;
    const int true_stripe = int(std::floor(view.truth.projector_v[i] + 0.5));
    const bool correct = PlainDecode(view.frames, rig.sequence, i) == true_stripe;
    count.correct += correct;
    const Eigen::Vector2d pixel(double(i % std::size_t(view.truth.width)), double(i / std::size_t(view.truth.width)));
    const Eigen::Vector3d ray = solo.camera.world_from_camera.rotation * solo.camera.capture->camera.PixelToRay(pixel);
    const RayHit hit = scene.Intersect(solo.camera.world_from_camera.translation, ray);
    if (hit.hit && std::abs(hit.normal.dot(ray.normalized())) >= std::cos(kMeasurableViewDeg * M_PI / 180)) {
      ++count.measurable;
      count.measurable_correct += correct;
    }
    for (int bit = 0; bit < 10; ++bit) {
      if (view.frames[std::size_t(rig.sequence.FindCodeFrame(PatternAxis::kV, bit, false))].data[i] ==
          view.frames[std::size_t(rig.sequence.FindCodeFrame(PatternAxis::kV, bit, true))].data[i]) {
        ++count.ties;
        break;
      }
    }
  }
  const ImageU16& white = view.frames[std::size_t(rig.sequence.FindRole(FrameRole::kWhite))];
  const double full = double((1 << bit_depth) - 1);
  const double centre = white.data[std::size_t(240) * 640 + 320] / full;
  EXPECT_GT(centre, 0.25) << "skin under the white frame at about 1 m is well exposed";
  EXPECT_LT(centre, 0.98) << "and not saturated";
  return count;
}

// With noise off (no shot or read noise, quantisation below the signal's
// resolution: 16-bit samples) and no optical blur (the pixel still integrates
// the pattern over its footprint, skin still scatters), the plain decode gives
// the true stripe: the rendered patterns lie exactly where the truth says.
// With the default blur the finest bit (4 stripes, 2.6 camera pixels per
// period) is blurred away where the surface is oblique, and pattern and
// inverse tie; at 8 bits they tie near every blurred edge. Tied pixels carry no
// information for a plain decoder; their shares are printed, and every
// remaining pixel still decodes right.
TEST(RenderCamera, NoiseFreeThresholdDecodeRecoversTheTrueStripe) {
  const DecodeCount ideal = NoiseFreeDecode(16, false);
  ASSERT_GT(ideal.lit, 40000) << "the ellipsoid should fill a good part of the view";
  const double fraction = double(ideal.correct) / double(ideal.lit);
  std::printf("noise off, no optical blur, 16-bit: %lld of %lld lit pixels (%.4f%%) decode the true stripe, "
              "%lld pixels with a tied bit\n",
              (long long)ideal.correct, (long long)ideal.lit, 100.0 * fraction, (long long)ideal.ties);
  // The finest stripes are 0.55 camera pixels wide: where the surface is seen
  // at a grazing angle a pixel's footprint spans a whole period of the finest
  // bit, which integrates to a tie. Every miss must be such a tie, and the
  // stripes must be right at 99.9% of the pixels that can be decoded.
  EXPECT_GE(ideal.correct + ideal.ties, ideal.lit);
  EXPECT_GE(double(ideal.correct) / double(ideal.lit - ideal.ties), 0.999);
  EXPECT_GE(fraction, 0.998) << ideal.correct << " of " << ideal.lit;
  // The simulator's promise: where a rangefinder can measure at all (view
  // within 75 degrees of the normal), a plain decode of the noise-free stack
  // gives the true stripe at 99.9% of lit, unshadowed pixels.
  ASSERT_GT(ideal.measurable, ideal.lit * 9 / 10);
  const double measurable_fraction = double(ideal.measurable_correct) / double(ideal.measurable);
  std::printf("  within %.0f degrees of the normal: %lld of %lld (%.4f%%)\n", kMeasurableViewDeg,
              (long long)ideal.measurable_correct, (long long)ideal.measurable, 100.0 * measurable_fraction);
  EXPECT_GE(measurable_fraction, 0.999);
  for (int bits : {16, 8}) {
    const DecodeCount blurred = NoiseFreeDecode(bits, true);
    std::printf("noise off, default blur, %d-bit: %.4f%% true stripe, %.4f%% with a tied bit\n", bits,
                100.0 * blurred.correct / blurred.lit, 100.0 * blurred.ties / blurred.lit);
    EXPECT_GE(blurred.correct + blurred.ties, blurred.lit) << "every error is a tie, never a wrong comparison";
  }
}

TEST(RenderCamera, DeterministicAndNoisy) {
  const Rig rig = LoadRig(kRigs + "tiny2.json");
  CaptureHeader header;
  header.created_utc = "2026-01-01T00:00:00Z";
  header.writer = "render_test";
  header.subject_id = "e";
  header.session_id = "s";
  const CaptureMetadata metadata = MakeCaptureMetadata(rig, header, Provenance::ForTool("render_test"));
  const std::unique_ptr<Subject> subject =
      MakeSkinSubject(MakeEllipsoid(150, 200, 400, Eigen::Vector3d(0, 0, 1000), 40, 80), SkinOptions(), "ellipsoid");
  const RayScene scene(subject->mesh());
  const SoloSetup solo = SoloRangefinder(rig, metadata, 0);
  const std::vector<Rigid3d> still(std::size_t(rig.sequence.num_frames()));
  const RenderedView a = RenderCamera(scene, *subject, solo.camera, solo.lights, still, Rigid3d(), RenderOptions(), 5);
  const RenderedView b = RenderCamera(scene, *subject, solo.camera, solo.lights, still, Rigid3d(), RenderOptions(), 5);
  const RenderedView c = RenderCamera(scene, *subject, solo.camera, solo.lights, still, Rigid3d(), RenderOptions(), 6);
  EXPECT_EQ(a.frames[0].data, b.frames[0].data);
  EXPECT_NE(a.frames[0].data, c.frames[0].data);  // another noise seed
  EXPECT_GT(a.hit_pixels, 100);
}

}  // namespace
}  // namespace polescan
