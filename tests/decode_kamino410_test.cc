// Sub-stripe decoding of a real capture nobody here made (kamino410/
// procam-calibration, 5 poses of a 9 x 7 chessboard about 3.4 m away, OpenCV
// Gray-code order, 1280 x 1024 camera, 1024 x 768 projector). The calibration
// shipped with the data is wrong, so the measure here needs none: a flat board
// maps camera pixels to projector pixels by a homography (up to the lenses'
// small distortion over the board), and the RMS residual of a homography fit to
// the decoded projector coordinates over the board is the decoder's noise.
// Whole-stripe codes carry at least their quantisation (0.29 px); sub-stripe
// decoding must be clearly better. The data lives outside the project and the
// test skips when it is absent.
#include <cmath>
#include <filesystem>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "polescan/bundle/capture_bundle.h"
#include "polescan/decode/space_code.h"
#include "tests/kamino410.h"

namespace polescan {
namespace {

namespace fs = std::filesystem;

struct BoardFit {
  std::int64_t board_pixels = 0, valid = 0;
  std::int64_t reasons[7] = {0, 0, 0, 0, 0, 0, 0};  // board pixels per mask bit
  double rms_u = 0, rms_v = 0;  // projector px
};

// Homography camera -> projector (least squares over every valid board pixel), per axis residual RMS.
BoardFit FitBoard(const SpaceCodeResult& r, const cv::Mat& board) {
  BoardFit fit;
  std::vector<cv::Point2f> camera, projector;
  for (int y = 0; y < r.height; ++y) {
    for (int x = 0; x < r.width; ++x) {
      if (!board.at<std::uint8_t>(y, x)) continue;
      ++fit.board_pixels;
      const std::size_t i = std::size_t(y) * std::size_t(r.width) + std::size_t(x);
      for (int bit = 0; bit < 7; ++bit) fit.reasons[bit] += (r.mask[i] >> bit) & 1;
      if (r.mask[i] != kDecodeValid) continue;
      ++fit.valid;
      camera.emplace_back(float(x), float(y));
      projector.emplace_back(r.coordinate[0][i], r.coordinate[1][i]);
    }
  }
  const cv::Mat h = cv::findHomography(camera, projector, 0);
  std::vector<cv::Point2f> mapped;
  cv::perspectiveTransform(camera, mapped, h);
  double su = 0, sv = 0;
  for (std::size_t k = 0; k < camera.size(); ++k) {
    su += std::pow(mapped[k].x - projector[k].x, 2);
    sv += std::pow(mapped[k].y - projector[k].y, 2);
  }
  fit.rms_u = std::sqrt(su / double(camera.size()));
  fit.rms_v = std::sqrt(sv / double(camera.size()));
  return fit;
}

TEST(DecodeKamino410, SubStripeBoardResidualIsClearlyBelowWholeStripe) {
  const std::string data = kamino410::FindData();
  if (data.empty()) GTEST_SKIP() << "kamino410/procam-calibration data not found: real-capture decoding not tested";
  const fs::path work = fs::path(::testing::TempDir()) / "decode_kamino410";
  fs::remove_all(work);
  fs::create_directories(work);
  for (int pose = 0; pose < 5; ++pose) {
    const ImportOptions import = kamino410::ImportPose(data, work, pose);
    RunImport(import);
    const CaptureReader reader(import.out_path);
    const RangefinderCapture& rf = reader.rangefinder(0);
    std::vector<cv::Point2f> corners;
    cv::Mat board;
    ASSERT_TRUE(kamino410::FindBoard(reader.ReadTexture<std::uint8_t>(0), &corners, &board)) << "pose " << pose;
    const std::vector<std::uint8_t> stack = reader.ReadStack<std::uint8_t>(0);
    const std::vector<ScanGeometry> scan = kamino410::ScanGeometries();
    SpaceCodeOptions whole, sub;
    whole.sub_stripe = false;
    const BoardFit a = FitBoard(
        DecodeSpaceCode(stack.data(), rf.camera.width, rf.camera.height, rf.sequence, 255.0, scan, whole), board);
    const BoardFit b = FitBoard(
        DecodeSpaceCode(stack.data(), rf.camera.width, rf.camera.height, rf.sequence, 255.0, scan, sub), board);
    std::printf("%s\n", fmt::format("kamino410 pose {}: board {} px; homography residual RMS, projector px: "
                                    "whole-stripe u {:.3f} v {:.3f} ({:.1f}% valid), sub-stripe u {:.3f} v {:.3f} "
                                    "({:.1f}% valid)",
                                    pose, a.board_pixels, a.rms_u, a.rms_v, 100.0 * a.valid / a.board_pixels, b.rms_u,
                                    b.rms_v, 100.0 * b.valid / b.board_pixels)
                            .c_str());
    std::printf("  sub-stripe board pixels by reason: low contrast %lld, saturated %lld, impossible %lld, unreliable %lld, "
                "inconsistent %lld, interfered %lld\n",
                (long long)b.reasons[1], (long long)b.reasons[2], (long long)b.reasons[3], (long long)b.reasons[4],
                (long long)b.reasons[5], (long long)b.reasons[6]);
    // The chessboard's black squares return little light at 3.4 m: there the
    // sub-stripe decoder finds too few edges and masks the pixels rather than
    // guess (whole-stripe decoding keeps them, with its quantisation).
    EXPECT_GT(b.valid, b.board_pixels * 4 / 10) << "pose " << pose;
    EXPECT_LT(b.rms_u, 0.25) << "pose " << pose;
    EXPECT_LT(b.rms_v, 0.25) << "pose " << pose;
    EXPECT_LT(b.rms_u, 0.6 * a.rms_u) << "pose " << pose;
    EXPECT_LT(b.rms_v, 0.6 * a.rms_v) << "pose " << pose;
  }
}

}  // namespace
}  // namespace polescan
