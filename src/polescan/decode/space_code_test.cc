// The sub-stripe decoder on synthetic stacks with exactly known projector
// coordinates: every sequence convention (Gray or binary code, with or
// without inverses), one or two axes, 8- and 16-bit samples.
#include "polescan/decode/space_code.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "polescan/util/error.h"

namespace polescan {
namespace {

constexpr int kWidth = 160, kHeight = 120;

// The projector coordinates of camera pixel (x, y): a tilted plane.
double U(double x, double y) { return 3.2 + 0.8 * x + 0.05 * y; }
double V(double x, double y) { return 5.1 + 0.02 * x + 0.7 * y; }

// Renders the stack: each pixel integrates the hard pattern over its
// footprint (8 x 8 samples), scaled between a dark and a bright level.
template <typename T>
std::vector<T> Render(const PatternSequence& s, double full_scale) {
  std::vector<T> stack(std::size_t(s.num_frames()) * kWidth * kHeight);
  const double dark = 0.05 * full_scale, bright = 0.8 * full_scale;
  for (int f = 0; f < s.num_frames(); ++f) {
    const FrameSpec& frame = s.frames[std::size_t(f)];
    for (int y = 0; y < kHeight; ++y) {
      for (int x = 0; x < kWidth; ++x) {
        double lit = 0;
        for (int sy = 0; sy < 8; ++sy) {
          for (int sx = 0; sx < 8; ++sx) {
            const double px = x - 0.5 + (sx + 0.5) / 8, py = y - 0.5 + (sy + 0.5) / 8;
            bool on = frame.role == FrameRole::kWhite;
            if (frame.role == FrameRole::kGrayCode || frame.role == FrameRole::kBinaryCode) {
              const AxisCoding& axis = *s.Axis(frame.axis);
              const double c = frame.axis == PatternAxis::kU ? U(px, py) : V(px, py);
              const long stripe = StripeOfCoordinate(axis, c);
              const long word = frame.role == FrameRole::kGrayCode ? (stripe ^ (stripe >> 1)) : stripe;
              on = ((word >> frame.bit) & 1) != (frame.inverse ? 1 : 0);
            }
            lit += on ? 1.0 / 64 : 0.0;
          }
        }
        stack[(std::size_t(f) * kHeight + std::size_t(y)) * kWidth + std::size_t(x)] =
            T(std::lround(dark + (bright - dark) * lit));
      }
    }
  }
  return stack;
}

struct Score {
  // Over the inner pixels: the share valid; over the valid pixels whose
  // estimate is a sub-stripe fit: RMS and largest error; over those with a
  // code (stripe or block): the largest error beyond what the code allows
  // (half its block, plus half the pixel's footprint of 0.8 stripes).
  double valid_fraction = 0, rms = 0, max_error = 0, code_excess = 0;
  std::int64_t fits = 0, codes = 0;
};

template <typename T>
Score Decode(const PatternSequence& s, double full_scale, bool sub_stripe) {
  const std::vector<T> stack = Render<T>(s, full_scale);
  std::vector<ScanGeometry> scan;
  for (const AxisCoding& a : s.axes) scan.push_back({a.axis == PatternAxis::kU, 1, 0});
  SpaceCodeOptions options;
  options.sub_stripe = sub_stripe;
  const SpaceCodeResult r = DecodeSpaceCode(stack.data(), kWidth, kHeight, s, full_scale, scan, options);
  Score score;
  double sum2 = 0;
  std::int64_t n = 0, inner = 0, valid = 0;
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      const std::size_t i = std::size_t(y) * kWidth + std::size_t(x);
      const bool border = x < 4 || y < 4 || x >= kWidth - 4 || y >= kHeight - 4;
      inner += !border;
      if (r.mask[i] != kRangeValid) continue;
      valid += !border;
      const RangeEstimate estimate = RangeEstimate(r.estimate[i]);
      // (A whole-stripe decode's codes all count as its result.)
      const bool fit = !sub_stripe || estimate == RangeEstimate::kFineFit || estimate == RangeEstimate::kWideFit ||
                       estimate == RangeEstimate::kNoiseFit;
      score.fits += fit;
      score.codes += !fit;
      for (std::size_t a = 0; a < s.axes.size(); ++a) {
        const double truth = s.axes[a].axis == PatternAxis::kU ? U(x, y) : V(x, y);
        const double e = r.coordinate[a][i] - truth;
        if (!fit) {
          const double allowed = (estimate == RangeEstimate::kStripeCode ? 0.5 : 2.0) + 0.4;
          score.code_excess = std::max(score.code_excess, std::abs(e) - allowed);
          continue;
        }
        sum2 += e * e;
        score.max_error = std::max(score.max_error, std::abs(e));
        ++n;
      }
    }
  }
  score.valid_fraction = double(valid) / double(inner);
  score.rms = std::sqrt(sum2 / double(std::max<std::int64_t>(1, n)));
  return score;
}

PatternSequence Sequence(bool two_axes, bool inverses, bool gray, WhiteBlackPlacement white_black) {
  GrayCodeSequenceOptions o;
  o.axes.push_back({PatternAxis::kU, 8, 1.0, 0.0});
  if (two_axes) o.axes.push_back({PatternAxis::kV, 7, 1.0, 0.0});
  o.inverses = inverses;
  o.gray = gray;
  o.white_black = white_black;
  return MakeGrayCodeSequence(o);
}

TEST(SpaceCode, EveryConventionDecodesToSubStripePrecision) {
  for (bool two_axes : {false, true}) {
    for (bool inverses : {true, false}) {
      for (bool gray : {true, false}) {
        const PatternSequence s = Sequence(two_axes, inverses, gray, WhiteBlackPlacement::kFirst);
        for (bool sixteen : {false, true}) {
          const Score sub = sixteen ? Decode<std::uint16_t>(s, 4095, true) : Decode<std::uint8_t>(s, 255, true);
          const Score whole = sixteen ? Decode<std::uint16_t>(s, 4095, false) : Decode<std::uint8_t>(s, 255, false);
          std::printf("%s axes, %s, %s, %s: valid %.3f; %lld fits: RMS %.4f max %.3f px; %lld codes: %.3f px beyond "
                      "their blocks; whole-stripe RMS %.3f px\n",
                      two_axes ? "two" : "one", inverses ? "inverses" : "no inverses", gray ? "Gray" : "binary",
                      sixteen ? "12-bit" : "8-bit", sub.valid_fraction, (long long)sub.fits, sub.rms, sub.max_error,
                      (long long)sub.codes, sub.code_excess, whole.rms);
          EXPECT_GT(sub.valid_fraction, 0.97);
          EXPECT_LT(sub.rms, 0.05) << "sub-stripe";
          EXPECT_LT(sub.max_error, 0.3);
          // The codes (the image's border rows and columns, where the fits
          // lack edges on one side) stay within their blocks.
          EXPECT_LE(sub.code_excess, 0.0);
          EXPECT_LT(sub.codes, sub.fits / 20);
          if (gray) {
            // Whole Gray-code stripes carry their quantisation (1 / sqrt(12) of a
            // stripe). (Plain binary code does worse: a pixel straddling a
            // boundary where many bits flip mixes them; the sub-stripe
            // decoder, reading one bit's edge at a time, does not.)
            EXPECT_GT(whole.rms, 0.25);
            EXPECT_LT(whole.rms, 0.35);
          }
        }
      }
    }
  }
}

// Coordinates that fall along the scan direction (sign -1): the same stack
// mirrored left-right and flipped top-bottom decodes to the mirrored truth.
TEST(SpaceCode, CoordinatesFallingAlongTheScanLine) {
  for (bool gray : {true, false}) {
    const PatternSequence s = Sequence(true, true, gray, WhiteBlackPlacement::kLast);
    const std::vector<std::uint8_t> stack = Render<std::uint8_t>(s, 255);
    std::vector<std::uint8_t> mirrored(stack.size());
    for (int f = 0; f < s.num_frames(); ++f) {
      for (int y = 0; y < kHeight; ++y) {
        for (int x = 0; x < kWidth; ++x) {
          mirrored[(std::size_t(f) * kHeight + std::size_t(kHeight - 1 - y)) * kWidth + std::size_t(kWidth - 1 - x)] =
              stack[(std::size_t(f) * kHeight + std::size_t(y)) * kWidth + std::size_t(x)];
        }
      }
    }
    const std::vector<ScanGeometry> scan = {{true, -1, 0}, {false, -1, 0}};
    const SpaceCodeResult r = DecodeSpaceCode(mirrored.data(), kWidth, kHeight, s, 255.0, scan);
    double sum2 = 0;
    std::int64_t n = 0;
    for (int y = 4; y < kHeight - 4; ++y) {
      for (int x = 4; x < kWidth - 4; ++x) {
        const std::size_t i = std::size_t(y) * kWidth + std::size_t(x);
        if (r.mask[i] != kRangeValid) continue;
        const double ox = kWidth - 1 - x, oy = kHeight - 1 - y;
        sum2 += std::pow(r.coordinate[0][i] - U(ox, oy), 2) + std::pow(r.coordinate[1][i] - V(ox, oy), 2);
        n += 2;
      }
    }
    const double inner = double(kWidth - 8) * double(kHeight - 8);
    EXPECT_GT(double(n / 2), 0.97 * inner) << (gray ? "Gray" : "binary");
    EXPECT_LT(std::sqrt(sum2 / double(n)), 0.05) << (gray ? "Gray" : "binary");
    // With the wrong sign every edge runs against the geometry: no fit
    // holds, and only the codes (which need no direction) are left.
    const std::vector<ScanGeometry> wrong = {{true, 1, 0}, {false, 1, 0}};
    const SpaceCodeResult w = DecodeSpaceCode(mirrored.data(), kWidth, kHeight, s, 255.0, wrong);
    std::int64_t fits = 0;
    for (std::size_t i = 0; i < w.mask.size(); ++i) {
      fits += w.mask[i] == kRangeValid && w.estimate[i] <= std::uint8_t(RangeEstimate::kNoiseFit);
    }
    EXPECT_LT(fits, std::int64_t(inner / 100)) << (gray ? "Gray" : "binary");
  }
}

// Every output array, bit for bit (NaNs included).
bool SameBytes(const SpaceCodeResult& a, const SpaceCodeResult& b) {
  auto same = [](const auto& x, const auto& y) {
    return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(x[0])) == 0;
  };
  if (!same(a.mask, b.mask) || !same(a.contrast, b.contrast) || !same(a.estimate, b.estimate) ||
      !same(a.reason, b.reason)) {
    return false;
  }
  if (a.coordinate.size() != b.coordinate.size()) return false;
  for (std::size_t k = 0; k < a.coordinate.size(); ++k) {
    if (!same(a.coordinate[k], b.coordinate[k]) || !same(a.residual_px[k], b.residual_px[k])) return false;
  }
  return std::memcmp(a.reason_count, b.reason_count, sizeof a.reason_count) == 0;
}

TEST(SpaceCode, SameBytesWithEveryInstructionSetAndThreadCount) {
  // Archival re-runs must give the same bytes on another machine: the kernel
  // compiled for AVX-512, AVX2 and the x86-64 baseline, at 1 and 2 threads.
  // Noisy stacks with shadowed and foreign-lit patches, so that every
  // borderline decision (masks, refits, interference) is exercised.
  const std::vector<std::string> sets = DecodeInstructionSets();
  ASSERT_FALSE(sets.empty());
  EXPECT_EQ(sets.back(), "generic");
  std::printf("instruction sets here: %zu (best: %s)\n", sets.size(), sets.front().c_str());
  struct Case {
    PatternSequence sequence;
    double full_scale;
    std::vector<ScanGeometry> scan;
  };
  // Ten and nine bits whose stripes cross 256 (the 8-bit kernel's second
  // byte plane, bits 8 and up).
  GrayCodeSequenceOptions wide;
  wide.axes = {{PatternAxis::kU, 10, 1.0, -200.0}, {PatternAxis::kV, 9, 1.0, -250.0}};
  const std::vector<Case> cases = {
      {Sequence(true, true, true, WhiteBlackPlacement::kLast), 255, {{true, 1, 0}, {false, 1, 0}}},
      {MakeGrayCodeSequence(wide), 255, {{true, 1, 0}, {false, 1, 0}}},
      {Sequence(true, false, true, WhiteBlackPlacement::kFirst), 4095, {{true, 1, 200}, {false, 1, 0}}},
      {Sequence(false, true, false, WhiteBlackPlacement::kNone), 255, {{true, 1, 0}}},
  };
  for (const bool slot_mates : {false, true}) {
    SpaceCodeOptions options;
    options.foreign_projectors = slot_mates;
    for (const Case& c : cases) {
      std::vector<std::uint16_t> stack = Render<std::uint16_t>(c.sequence, c.full_scale);
      std::uint32_t state = 12345;
      const std::size_t plane = std::size_t(kWidth) * kHeight;
      for (std::size_t i = 0; i < stack.size(); ++i) {
        state = state * 1664525u + 1013904223u;
        const std::size_t pixel = i % plane, frame = i / plane;
        const int x = int(pixel % kWidth), y = int(pixel / kWidth);
        double v = double(stack[i]) + (double(state >> 24) - 127.5) * c.full_scale / 2000;
        if (x > 120 && y > 80) v *= 0.04;  // shadow
        if (x < 30 && y < 30 && (frame + std::size_t(x / 3)) % 3 == 0) {
          v += 0.3 * c.full_scale;  // foreign light
        }
        stack[i] = std::uint16_t(std::lround(std::min(c.full_scale, std::max(0.0, v))));
      }
      std::vector<std::uint8_t> stack8(stack.begin(), stack.end());
      SpaceCodeResult reference;
      DecodeSpaceCodeInto(stack.data(), kWidth, kHeight, c.sequence, c.full_scale, c.scan, options, &reference, "generic");
      EXPECT_GT(reference.valid_pixels, 0);
      EXPECT_GT(reference.reason_count[1] + reference.reason_count[4] + reference.reason_count[5], 0);
      SpaceCodeResult reference8;
      if (c.full_scale == 255) {
        DecodeSpaceCodeInto(stack8.data(), kWidth, kHeight, c.sequence, 255.0, c.scan, options, &reference8, "generic");
        EXPECT_TRUE(SameBytes(reference8, reference)) << "8 and 16 bits";
      }
      for (const std::string& set : sets) {
        for (int threads : {1, 2}) {
          tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
          SpaceCodeResult r;
          DecodeSpaceCodeInto(stack.data(), kWidth, kHeight, c.sequence, c.full_scale, c.scan, options, &r, set);
          EXPECT_TRUE(SameBytes(r, reference)) << set << " at " << threads << " threads";
          if (c.full_scale == 255) {
            // Reusing a result's memory changes nothing either.
            DecodeSpaceCodeInto(stack8.data(), kWidth, kHeight, c.sequence, 255.0, c.scan, options, &r, set);
            EXPECT_TRUE(SameBytes(r, reference8)) << set << " at " << threads << " threads, 8 bits, reused";
          }
        }
      }
      // A crop of odd size: rows that end in a partial block of every vector
      // loop (the AVX-512 ones run theirs under a mask), and a partial tile.
      constexpr int kCropWidth = 157, kCropHeight = 117;
      auto crop_of = [&](const auto& full) {
        std::vector<typename std::decay_t<decltype(full)>::value_type> crop(std::size_t(c.sequence.num_frames()) *
                                                                            kCropWidth * kCropHeight);
        for (std::size_t f = 0; f < std::size_t(c.sequence.num_frames()); ++f) {
          for (std::size_t y = 0; y < std::size_t(kCropHeight); ++y) {
            for (std::size_t x = 0; x < std::size_t(kCropWidth); ++x) {
              crop[(f * kCropHeight + y) * kCropWidth + x] = full[(f * kHeight + y) * kWidth + x];
            }
          }
        }
        return crop;
      };
      const std::vector<std::uint16_t> crop = crop_of(stack);
      const std::vector<std::uint8_t> crop8 = crop_of(stack8);
      SpaceCodeResult crop_reference, crop_reference8;
      DecodeSpaceCodeInto(crop.data(), kCropWidth, kCropHeight, c.sequence, c.full_scale, c.scan, options,
                          &crop_reference, "generic");
      EXPECT_GT(crop_reference.valid_pixels, 0);
      if (c.full_scale == 255) {
        DecodeSpaceCodeInto(crop8.data(), kCropWidth, kCropHeight, c.sequence, 255.0, c.scan, options,
                            &crop_reference8, "generic");
      }
      for (const std::string& set : sets) {
        SpaceCodeResult r;
        DecodeSpaceCodeInto(crop.data(), kCropWidth, kCropHeight, c.sequence, c.full_scale, c.scan, options, &r, set);
        EXPECT_TRUE(SameBytes(r, crop_reference)) << set << ", 157 x 117 crop";
        if (c.full_scale == 255) {
          DecodeSpaceCodeInto(crop8.data(), kCropWidth, kCropHeight, c.sequence, 255.0, c.scan, options, &r, set);
          EXPECT_TRUE(SameBytes(r, crop_reference8)) << set << ", 157 x 117 crop, 8 bits";
        }
      }
    }
  }
  SpaceCodeResult r;
  const std::vector<std::uint8_t> stack = Render<std::uint8_t>(cases[0].sequence, 255);
  EXPECT_THROW(DecodeSpaceCodeInto(stack.data(), kWidth, kHeight, cases[0].sequence, 255.0, cases[0].scan, {}, &r, "sse9"),
               InputError);
}

// A second projector lighting part of the scene with the same sequence:
// its light fades from `peak` x the own projector's at x = 0 to nothing at
// x = 60 (as at the edge of its beam), its coordinate at a pixel is
// `gain` x the own one + `offset`; the surface is steep for the own
// projector (3 stripes per pixel: the finest bits blurred). Returns the
// pixels of the patch off by more than a stripe, and the valid ones.
std::pair<std::int64_t, std::int64_t> ForeignPatch(double peak, double gain, double offset,
                                                   const SpaceCodeOptions& options) {
  GrayCodeSequenceOptions o;
  o.axes.push_back({PatternAxis::kU, 10, 1.0, 0.0});
  const PatternSequence s = MakeGrayCodeSequence(o);
  auto own = [](double x, double y) { return 20 + 3.0 * x + 0.2 * y; };
  const std::size_t plane = std::size_t(kWidth) * kHeight;
  std::vector<std::uint8_t> stack(std::size_t(s.num_frames()) * plane);
  for (int f = 0; f < s.num_frames(); ++f) {
    const FrameSpec& frame = s.frames[std::size_t(f)];
    auto lit = [&](double c) {
      if (frame.role != FrameRole::kGrayCode) return frame.role == FrameRole::kWhite;
      const long stripe = StripeOfCoordinate(s.axes[0], c);
      return (((stripe ^ (stripe >> 1)) >> frame.bit) & 1) != (frame.inverse ? 1 : 0);
    };
    for (int y = 0; y < kHeight; ++y) {
      for (int x = 0; x < kWidth; ++x) {
        const double fade = x < 60 ? peak * (1.0 - x / 60.0) : 0.0;
        double light = 0;
        for (int sy = 0; sy < 4; ++sy) {
          for (int sx = 0; sx < 4; ++sx) {
            const double px = x - 0.5 + (sx + 0.5) / 4, py = y - 0.5 + (sy + 0.5) / 4;
            const double c = own(px, py);
            light += (lit(c) + fade * lit(gain * c + offset)) / 16;
          }
        }
        stack[std::size_t(f) * plane + std::size_t(y) * kWidth + std::size_t(x)] =
            std::uint8_t(std::lround(std::min(255.0, 10 + 150 * light)));
      }
    }
  }
  const SpaceCodeResult r = DecodeSpaceCode(stack.data(), kWidth, kHeight, s, 255.0, {{true, 1, 0}}, options);
  std::int64_t wrong = 0, valid = 0;
  for (int y = 4; y < kHeight - 4; ++y) {
    for (int x = 8; x < 70; ++x) {
      const std::size_t i = std::size_t(y) * kWidth + std::size_t(x);
      if (r.mask[i] != kRangeValid) continue;
      ++valid;
      wrong += std::abs(r.coordinate[0][i] - own(x, y)) > 1.0;
    }
  }
  return {wrong, valid};
}

// With slot-mates no pixel of the patch is off by a stripe; without the
// interference test some are. (Not covered, and not detectable from the
// swings: a foreign code within a few stripes of the own one, where every
// coarse bit agrees; with gain 1 and offset 3 here, 28 of 6,944 pixels are
// off by more than a stripe with or without the test.)
TEST(SpaceCode, ForeignLightIsMaskedNotMeasured) {
  SpaceCodeOptions with, without, alone;
  with.foreign_projectors = true;      // without: the medium bits' test only
  alone.interference_ratio = 0;
  std::int64_t wrong_alone = 0, wrong_medium = 0;
  for (double gain : {0.9, 1.1}) {
    for (double offset : {40.0, 300.0}) {
      const auto a = ForeignPatch(0.6, gain, offset, with), b = ForeignPatch(0.6, gain, offset, without),
                 c = ForeignPatch(0.6, gain, offset, alone);
      std::printf("foreign light 0.6, gain %.1f, offset %3.0f stripes: off by > 1 stripe / valid: %lld / %lld with "
                  "slot-mates, %lld / %lld without, %lld / %lld with the interference test off\n",
                  gain, offset, (long long)a.first, (long long)a.second, (long long)b.first, (long long)b.second,
                  (long long)c.first, (long long)c.second);
      EXPECT_EQ(a.first, 0) << "gain " << gain << " offset " << offset;
      EXPECT_GT(a.second, 1000) << "the patch's weakly lit part still measures";
      wrong_medium += b.first;
      wrong_alone += c.first;
    }
  }
  EXPECT_GT(wrong_alone, 0) << "the patch must be a case the test is needed for";
  // Without slot-mates only the medium bits' test runs: over the four
  // patches it still leaves fewer wrong pixels than no test.
  EXPECT_LT(wrong_medium, wrong_alone);
}

TEST(SpaceCode, RefusesBadOptions) {
  // Each bad value is refused with a reason naming its option.
  auto refused = [](const char* name, void (*spoil)(SpaceCodeOptions*)) {
    SpaceCodeOptions o;
    spoil(&o);
    std::string why;
    EXPECT_FALSE(o.Check(&why)) << name;
    EXPECT_NE(why.find(name), std::string::npos) << why;
  };
  refused("window_px", [](SpaceCodeOptions* o) { o->window_px = 0; });
  refused("wide_window_px", [](SpaceCodeOptions* o) { o->wide_window_px = 2; });
  refused("interference_ratio", [](SpaceCodeOptions* o) { o->interference_ratio = 1.5; });
  refused("interference_coarse_ratio", [](SpaceCodeOptions* o) { o->interference_coarse_ratio = -0.1; });
  refused("interference_grow_ratio", [](SpaceCodeOptions* o) { o->interference_grow_ratio = 2; });
  refused("failed_neighbours", [](SpaceCodeOptions* o) { o->failed_neighbours = 9; });
  refused("interference_noise_sigmas", [](SpaceCodeOptions* o) { o->interference_noise_sigmas = -1; });
  refused("fallback_window_px", [](SpaceCodeOptions* o) { o->fallback_window_px = 2; });
  refused("weak_edge_sigmas", [](SpaceCodeOptions* o) { o->weak_edge_sigmas = -1; });
  refused("noise_fit_floor_px", [](SpaceCodeOptions* o) { o->noise_fit_floor_px = 0; });
  refused("noise_fit_max_chi2", [](SpaceCodeOptions* o) { o->noise_fit_max_chi2 = 0; });
  refused("noise_fit_max_sigma_stripes", [](SpaceCodeOptions* o) { o->noise_fit_max_sigma_stripes = 0; });
  refused("certain_bit_sigmas", [](SpaceCodeOptions* o) { o->certain_bit_sigmas = -1; });
  refused("systematic_fraction", [](SpaceCodeOptions* o) { o->systematic_fraction = 1; });
  refused("max_block_bits", [](SpaceCodeOptions* o) { o->max_block_bits = 9; });
  refused("stripe_average_px", [](SpaceCodeOptions* o) { o->stripe_average_px = 9; });
}

// Gaussian noise of variance a + g L per sample (L the noiseless sample)
// added to a rendered stack; the estimate recovers a and g.
TEST(SpaceCode, NoiseModelIsRecoveredFromTheStack) {
  const PatternSequence s = Sequence(true, true, true, WhiteBlackPlacement::kLast);
  for (const auto& [a, g] : std::vector<std::pair<double, double>>{{0.5, 0.02}, {4.0, 0.0}, {0.1, 0.08}}) {
    std::vector<std::uint16_t> stack = Render<std::uint16_t>(s, 4095);
    // An albedo falling from left to right, so that the levels span a range.
    const std::size_t plane = std::size_t(kWidth) * kHeight;
    for (std::size_t i = 0; i < stack.size(); ++i) {
      const double albedo = 1.0 - 0.8 * double((i % plane) % kWidth) / kWidth;
      stack[i] = std::uint16_t(std::lround(double(stack[i]) * albedo));
    }
    std::uint64_t state = 99;
    auto gaussian = [&] {
      // Box-Muller from a 64-bit LCG: deterministic.
      state = state * 6364136223846793005ull + 1442695040888963407ull;
      const double u1 = (double(state >> 11) + 1.0) / 9007199254740993.0;
      state = state * 6364136223846793005ull + 1442695040888963407ull;
      const double u2 = double(state >> 11) / 9007199254740992.0;
      return std::sqrt(-2 * std::log(u1)) * std::cos(6.283185307179586 * u2);
    };
    for (std::uint16_t& v : stack) {
      const double level = double(v);
      v = std::uint16_t(std::lround(std::clamp(level + std::sqrt(a + g * level) * gaussian(), 0.0, 4095.0)));
    }
    const std::vector<ScanGeometry> scan = {{true, 1, 0}, {false, 1, 0}};
    const NoiseModel m = EstimateNoise(stack.data(), kWidth, kHeight, s, scan, 4095.0);
    std::printf("noise a %.2f g %.3f: estimated a %.2f g %.4f from %lld second differences; sigma at 2000: %.2f, true %.2f\n",
                a, g, m.read_dn2, m.gain_dn, (long long)m.samples, m.Sigma(2000), std::sqrt(a + g * 2000));
    EXPECT_GT(m.samples, 1000);
    // Sigma within 15% at mid and high levels (the rounding to integers adds 1/12).
    EXPECT_NEAR(m.Sigma(1000), std::sqrt(a + 1.0 / 12 + g * 1000), 0.15 * std::sqrt(a + g * 1000));
    EXPECT_NEAR(m.Sigma(2500), std::sqrt(a + 1.0 / 12 + g * 2500), 0.15 * std::sqrt(a + g * 2500));
  }
}

// The finest bits swing only a few percent of white - black (veiling light
// fills in their dark stripes, as on real captures) and noise is added: the
// fits lose pixels, and the fallbacks keep every pixel the whole-stripe
// decode keeps, at no worse accuracy where they fall back; without
// fallbacks those pixels are masked.
TEST(SpaceCode, WeakFineBitsFallBackInsteadOfMasking) {
  const PatternSequence s = Sequence(false, true, true, WhiteBlackPlacement::kLast);
  std::vector<std::uint8_t> stack;
  {
    const std::vector<std::uint16_t> clean = Render<std::uint16_t>(s, 4095);
    const std::size_t plane = std::size_t(kWidth) * kHeight;
    stack.resize(clean.size());
    std::uint32_t state = 7;
    for (int f = 0; f < s.num_frames(); ++f) {
      const FrameSpec& frame = s.frames[std::size_t(f)];
      // Bits 0..2 (runs of 2 to 8 stripes) keep 4%, 8% and 20% of their swing about the midpoint.
      constexpr double kKeep[3] = {0.04, 0.08, 0.2};
      const double keep = frame.role == FrameRole::kGrayCode && frame.bit <= 2 ? kKeep[frame.bit] : 1.0;
      for (std::size_t i = 0; i < plane; ++i) {
        const double v = double(clean[std::size_t(f) * plane + i]) / 4095.0 * 255.0;
        const double mid = 0.5 * (0.05 + 0.8) * 255.0;
        state = state * 1664525u + 1013904223u;
        const double noise = (double(state >> 8) / 16777216.0 - 0.5) * 6.0;  // uniform +-3 samples
        stack[std::size_t(f) * plane + i] = std::uint8_t(std::lround(std::clamp(mid + (v - mid) * keep + noise, 0.0, 255.0)));
      }
    }
  }
  const std::vector<ScanGeometry> scan = {{true, 1, 0}};
  SpaceCodeOptions whole_options, off;
  whole_options.sub_stripe = false;
  off.fallback = false;
  const SpaceCodeResult r = DecodeSpaceCode(stack.data(), kWidth, kHeight, s, 255.0, scan);
  const SpaceCodeResult whole = DecodeSpaceCode(stack.data(), kWidth, kHeight, s, 255.0, scan, whole_options);
  const SpaceCodeResult without = DecodeSpaceCode(stack.data(), kWidth, kHeight, s, 255.0, scan, off);
  std::int64_t whole_valid = 0, covered = 0, fell_back = 0, lost_without = 0;
  double sum2 = 0, whole_sum2 = 0;
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      const std::size_t i = std::size_t(y) * kWidth + std::size_t(x);
      if (whole.mask[i] != kRangeValid) continue;
      ++whole_valid;
      covered += r.mask[i] == kRangeValid;
      if (r.mask[i] != kRangeValid || r.estimate[i] < std::uint8_t(RangeEstimate::kNoiseFit)) continue;
      ++fell_back;
      lost_without += without.mask[i] != kRangeValid;
      sum2 += std::pow(r.coordinate[0][i] - U(x, y), 2);
      whole_sum2 += std::pow(whole.coordinate[0][i] - U(x, y), 2);
    }
  }
  const double rms = std::sqrt(sum2 / double(std::max<std::int64_t>(1, fell_back)));
  const double whole_rms = std::sqrt(whole_sum2 / double(std::max<std::int64_t>(1, fell_back)));
  std::printf("weak fine bits: whole-stripe valid %lld, default valid there %lld (%.2f%%); %lld fell back (RMS %.3f px, "
              "whole-stripe %.3f px on them); without fallbacks %lld of them masked\n",
              (long long)whole_valid, (long long)covered, 100.0 * double(covered) / double(whole_valid),
              (long long)fell_back, rms, whole_rms, (long long)lost_without);
  EXPECT_GE(covered, whole_valid * 99 / 100);
  EXPECT_GT(fell_back, whole_valid / 50) << "the case must need the fallbacks";
  EXPECT_LE(rms, whole_rms);
  EXPECT_GT(lost_without, fell_back / 2);
}

}  // namespace
}  // namespace polescan
