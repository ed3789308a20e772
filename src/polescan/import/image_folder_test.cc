#include "polescan/import/image_folder.h"

#include <algorithm>
#include <functional>

#include <gtest/gtest.h>

#include "polescan/import/internal/import_test_data.h"
#include "polescan/util/error.h"
#include "tests/support/testing.h"

namespace polescan {
namespace {

using testing::ErrorOf;

using namespace import_testing;

TEST(NaturalOrder, NumbersCompareByValue) {
  EXPECT_TRUE(NaturalLess("graycode_2.png", "graycode_10.png"));
  EXPECT_FALSE(NaturalLess("graycode_10.png", "graycode_2.png"));
  EXPECT_TRUE(NaturalLess("graycode_02.png", "graycode_10.png"));
  EXPECT_TRUE(NaturalLess("a9", "b1"));
  EXPECT_TRUE(NaturalLess("img", "img0"));
  EXPECT_TRUE(NaturalLess("x_99999999999999999999999", "x_100000000000000000000000"));  // no overflow
  // Equal values with different zero padding: a total order all the same.
  EXPECT_TRUE(NaturalLess("img_01", "img_1"));
  EXPECT_FALSE(NaturalLess("img_1", "img_01"));
  EXPECT_FALSE(NaturalLess("same", "same"));
  std::vector<std::string> names = {"g_10.png", "g_1.png", "g_0.png", "g_2.png", "g_20.png", "g_3.png"};
  std::sort(names.begin(), names.end(), NaturalLess);
  EXPECT_EQ(names, (std::vector<std::string>{"g_0.png", "g_1.png", "g_2.png", "g_3.png", "g_10.png", "g_20.png"}));
}

TEST(ImageFolder, ListsImageFilesOnlyInNaturalOrder) {
  const fs::path dir = FreshDir("list");
  const ImageU8 image(4, 3, 1, 7);
  for (const char* name : {"graycode_10.png", "graycode_2.PNG", "graycode_1.tif", "pattern_0.png", ".hidden.png"}) {
    WriteImage(dir / name, image);
  }
  WriteText(dir / "notes.txt", "not an image");
  fs::create_directories(dir / "sub.png");  // a folder with an image-like name
  EXPECT_EQ(ListImageFiles(dir.string(), ""),
            (std::vector<std::string>{"graycode_1.tif", "graycode_2.PNG", "graycode_10.png", "pattern_0.png"}));
  EXPECT_EQ(ListImageFiles(dir.string(), "graycode_*"),
            (std::vector<std::string>{"graycode_1.tif", "graycode_2.PNG", "graycode_10.png"}));
  EXPECT_TRUE(ListImageFiles(dir.string(), "nothing*").empty());
  const std::string missing = ErrorOf([&] { ListImageFiles((dir / "absent").string(), ""); });
  EXPECT_NE(missing.find("absent: image folder does not exist"), std::string::npos) << missing;
}

TEST(ImageFolder, ReadsGreyAndSixteenBit) {
  const fs::path dir = FreshDir("read");
  ImageU8 grey(5, 4, 1);
  for (std::size_t i = 0; i < grey.data.size(); ++i) grey.data[i] = std::uint8_t(i * 11);
  WriteImage(dir / "g.png", grey);
  const LoadedImage g = ReadImageFile((dir / "g.png").string(), ColorToGrey::kLuma);
  EXPECT_EQ(g.header.width, 5);
  EXPECT_EQ(g.header.height, 4);
  EXPECT_EQ(g.header.sample_bits, 8);
  EXPECT_EQ(g.grey8.data, grey.data);
  EXPECT_TRUE(g.grey16.empty());

  ImageU16 deep(5, 4, 1);
  for (std::size_t i = 0; i < deep.data.size(); ++i) deep.data[i] = std::uint16_t(i * 3000);
  for (const char* name : {"d.png", "d.tif"}) {
    WriteImage(dir / name, deep);
    const LoadedImage d = ReadImageFile((dir / name).string(), ColorToGrey::kLuma);
    EXPECT_EQ(d.header.sample_bits, 16) << name;
    EXPECT_EQ(d.grey16.data, deep.data) << name;
  }

  // BMP exactly; JPEG (lossy, at quality 100) within a few counts.
  WriteImage(dir / "g.bmp", grey);
  EXPECT_EQ(ReadImageFile((dir / "g.bmp").string(), ColorToGrey::kRefuse).grey8.data, grey.data);
  ImageU8 smooth(16, 16, 1);
  for (int y = 0; y < 16; ++y) {
    for (int x = 0; x < 16; ++x) smooth.at(y, x) = std::uint8_t(100 + 4 * x + 2 * y);
  }
  WriteImage(dir / "s.jpg", smooth);
  const LoadedImage j = ReadImageFile((dir / "s.jpg").string(), ColorToGrey::kLuma);
  EXPECT_EQ(j.header.format, "jpeg");
  ASSERT_EQ(j.grey8.data.size(), smooth.data.size());
  for (std::size_t i = 0; i < smooth.data.size(); ++i) EXPECT_NEAR(j.grey8.data[i], smooth.data[i], 4) << i;
}

TEST(ImageFolder, ColourBecomesLumaOrIsRefused) {
  const fs::path dir = FreshDir("colour");
  // RGB pixels: pure red, green, blue, white, and an exact tie 0.5.
  const std::vector<std::uint8_t> rgb = {255, 0, 0, 0, 255, 0, 0, 0, 255, 200, 200, 200};
  WriteImage(dir / "c.png", 4, 1, 3, rgb);
  const LoadedImage c = ReadImageFile((dir / "c.png").string(), ColorToGrey::kLuma, true);
  EXPECT_EQ(c.header.channels, 3);
  // round(0.299 * 255) = 76, round(0.587 * 255) = 150 (149.685), round(0.114 * 255) = 29 (29.07).
  EXPECT_EQ(c.grey8.data, (std::vector<std::uint8_t>{76, 150, 29, 200}));
  EXPECT_EQ(c.rgb8.data, rgb);
  const std::string refused = ErrorOf([&] { ReadImageFile((dir / "c.png").string(), ColorToGrey::kRefuse); });
  EXPECT_NE(refused.find("c.png: a colour image (R, G, B differ at pixel (0, 0))"), std::string::npos) << refused;

  // RGBA: alpha is ignored and not premultiplied.
  const std::vector<std::uint8_t> rgba = {100, 100, 100, 0, 50, 50, 50, 128};
  WriteImage(dir / "a.png", 2, 1, 4, rgba);
  const LoadedImage a = ReadImageFile((dir / "a.png").string(), ColorToGrey::kRefuse);
  EXPECT_EQ(a.grey8.data, (std::vector<std::uint8_t>{100, 50}));

  // Grey stored as RGB is grey in either mode.
  WriteImage(dir / "g.bmp", 2, 1, 3, std::vector<std::uint8_t>{9, 9, 9, 250, 250, 250});
  EXPECT_EQ(ReadImageFile((dir / "g.bmp").string(), ColorToGrey::kRefuse).grey8.data,
            (std::vector<std::uint8_t>{9, 250}));
}

TEST(ImageFolder, RefusesWhatIsNotAnImportableImage) {
  const fs::path dir = FreshDir("refuse");
  WriteText(dir / "fake.png", "this is not a PNG");
  EXPECT_NE(ErrorOf([&] { ReadImageHeader((dir / "fake.png").string()); }).find("fake.png: cannot read the image"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { ReadImageHeader((dir / "none.png").string()); }).find("none.png: image file does not exist"),
            std::string::npos);
  // Float samples.
  {
    auto out = OIIO::ImageOutput::create((dir / "f.tif").string());
    const OIIO::ImageSpec spec(2, 2, 1, OIIO::TypeDesc::FLOAT);
    const float data[4] = {0, 0.5f, 1, 0.25f};
    ASSERT_TRUE(out->open((dir / "f.tif").string(), spec) && out->write_image(OIIO::TypeDesc::FLOAT, data) && out->close());
  }
  const std::string f = ErrorOf([&] { ReadImageHeader((dir / "f.tif").string()); });
  EXPECT_NE(f.find("f.tif: samples are float; polescan imports 8- or 16-bit unsigned integer images"), std::string::npos) << f;
}

}  // namespace
}  // namespace polescan
