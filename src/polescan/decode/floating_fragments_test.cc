// MaskFloatingFragments on synthetic range images: a slot-mate's light
// decoded in a shadow floats in front of the body; hands and small pieces of
// the body itself do not.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "polescan/decode/decode_capture.h"

namespace polescan {
namespace {

// 200 x 150 range image of a wall at 1000 mm, everything valid.
RangeImage Wall() {
  RangeImage image;
  image.id = "T";
  image.width = 200;
  image.height = 150;
  image.camera.width = 200;
  image.camera.height = 150;
  image.camera.fx = image.camera.fy = 200;
  image.camera.cx = 99.5;
  image.camera.cy = 74.5;
  image.coded_axes = {PatternAxis::kV};
  image.AllocatePixels();
  for (std::size_t i = 0; i < image.num_pixels(); ++i) {
    image.mask[i] = kRangeValid;
    image.xyz_mm[3 * i + 2] = 1000;
    image.projector_px[0][i] = 1;
  }
  image.UpdateCounts();
  return image;
}

void Patch(RangeImage* image, int x0, int y0, int w, int h, float depth, std::uint8_t mask = kRangeValid) {
  for (int y = y0; y < y0 + h; ++y) {
    for (int x = x0; x < x0 + w; ++x) {
      const std::size_t i = std::size_t(y) * std::size_t(image->width) + std::size_t(x);
      image->mask[i] = mask;
      image->xyz_mm[3 * i + 2] = mask == kRangeValid ? depth : std::numeric_limits<float>::quiet_NaN();
    }
  }
}

TEST(FloatingFragments, APatchInFrontOfItsSurroundingsIsMasked) {
  RangeImage image = Wall();
  Patch(&image, 20, 20, 20, 20, 400);  // 400 px, 600 mm in front
  EXPECT_EQ(MaskFloatingFragments(&image, 1500, 150), 400);
  EXPECT_EQ(image.counts.inconsistent, 400);
  EXPECT_TRUE(std::isnan(image.xyz_mm[3 * (30 * 200 + 30) + 2]));
  EXPECT_TRUE(std::isnan(image.projector_px[0][30 * 200 + 30]));
}

TEST(FloatingFragments, AnIslandInFrontOfTheViewIsMasked) {
  RangeImage image = Wall();
  Patch(&image, 10, 10, 40, 40, 0, kRangeLowContrast);  // a shadow ...
  Patch(&image, 20, 20, 20, 20, 350);                   // ... with the foreign patch inside it
  EXPECT_EQ(MaskFloatingFragments(&image, 1500, 150), 400);
}

TEST(FloatingFragments, HandsAndTheBodyItselfStay) {
  RangeImage image = Wall();
  Patch(&image, 60, 40, 60, 60, 700);   // a hand in front of the torso: 3600 px, above the limit
  Patch(&image, 150, 20, 10, 10, 960);  // a small piece only 40 mm in front
  Patch(&image, 10, 100, 40, 40, 0, kRangeLowContrast);
  Patch(&image, 20, 110, 10, 10, 990);  // an island at the body's own depth
  EXPECT_EQ(MaskFloatingFragments(&image, 1500, 150), 0);
  EXPECT_EQ(MaskFloatingFragments(&image, 0, 150), 0);  // off
}

}  // namespace
}  // namespace polescan
