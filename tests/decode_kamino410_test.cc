// Decoding a real capture nobody here made (kamino410/procam-calibration, 5
// poses of a 9 x 7 chessboard about 3.4 m away, OpenCV Gray-code order, 1280 x
// 1024 camera, 1024 x 768 projector), whose black squares return little
// light: there the fine bits swing a few percent of white - black and the
// sub-stripe fits fail. The data lives outside the project and the test skips
// when it is absent.
//
// 1. The sub-stripe fits' precision without any calibration: a flat board
//    maps camera pixels to projector pixels by a homography (up to the
//    lenses' small distortion), so the RMS residual of one fitted to the
//    fits' coordinates over the board is the decoder's noise. Whole stripes
//    carry at least their quantisation (0.29 px).
// 2. The fallbacks against the truth of the board's plane (the shipped
//    calibration is wrong, so one is recomputed from the five poses' fits,
//    and each pose's plane fitted to its fits' points): the default decode
//    keeps a point at 99% or more of the pixels where the whole-stripe
//    decode's point lies within 5 mm of the plane along its camera ray, and
//    where it falls back (noise fits and codes) its points lie nearer the
//    plane than the whole-stripe decode's at the same pixels.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "polescan/bundle/capture_bundle.h"
#include "polescan/calib/board_calibration.h"
#include "polescan/decode/space_code.h"
#include "polescan/geometry/triangulation.h"
#include "tests/kamino410.h"

namespace polescan {
namespace {

namespace fs = std::filesystem;

bool IsFit(const SpaceCodeResult& r, std::size_t i) {
  return r.mask[i] == kRangeValid && r.estimate[i] >= std::uint8_t(RangeEstimate::kFineFit) &&
         r.estimate[i] <= std::uint8_t(RangeEstimate::kWideFit);
}

// Homography camera -> projector (least squares over the board's pixels with
// a fine or wide fit), RMS residual per axis in projector pixels. With
// `all_valid`, over every valid pixel (the whole-stripe decode's).
struct Residual {
  std::int64_t pixels = 0;
  double u = 0, v = 0;
};
Residual HomographyResidual(const SpaceCodeResult& r, const cv::Mat& board, bool all_valid) {
  std::vector<cv::Point2f> camera, projector;
  for (int y = 0; y < r.height; ++y) {
    for (int x = 0; x < r.width; ++x) {
      const std::size_t i = std::size_t(y) * std::size_t(r.width) + std::size_t(x);
      if (!board.at<std::uint8_t>(y, x) || !(all_valid ? r.mask[i] == kRangeValid : IsFit(r, i))) continue;
      camera.emplace_back(float(x), float(y));
      projector.emplace_back(r.coordinate[0][i], r.coordinate[1][i]);
    }
  }
  const cv::Mat h = cv::findHomography(camera, projector, 0);
  std::vector<cv::Point2f> mapped;
  cv::perspectiveTransform(camera, mapped, h);
  Residual out;
  out.pixels = std::int64_t(camera.size());
  for (std::size_t k = 0; k < camera.size(); ++k) {
    out.u += std::pow(mapped[k].x - projector[k].x, 2) / double(camera.size());
    out.v += std::pow(mapped[k].y - projector[k].y, 2) / double(camera.size());
  }
  out.u = std::sqrt(out.u);
  out.v = std::sqrt(out.v);
  return out;
}

double Quantile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  const std::size_t k = std::size_t(p * double(v.size() - 1) + 0.5);
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
  return v[k];
}

struct Pose {
  std::unique_ptr<CaptureReader> reader;
  SpaceCodeResult whole, sub, no_fallback;
  cv::Mat board;
};

TEST(DecodeKamino410, FitsArePreciseAndFallbacksCoverTheWholeStripeDecode) {
  const std::string data = kamino410::FindData();
  if (data.empty()) GTEST_SKIP() << "kamino410/procam-calibration data not found: real-capture decoding not tested";
  const fs::path work = fs::path(::testing::TempDir()) / "decode_kamino410";
  fs::remove_all(work);
  fs::create_directories(work);
  const std::vector<ScanGeometry> scan = kamino410::ScanGeometries();
  std::vector<Pose> poses(5);
  std::vector<BoardView> views;
  for (int k = 0; k < 5; ++k) {
    const ImportOptions import = kamino410::ImportPose(data, work, k);
    RunImport(import);
    Pose& p = poses[std::size_t(k)];
    p.reader = std::make_unique<CaptureReader>(import.out_path);
    const RangefinderCapture& rf = p.reader->rangefinder(0);
    const std::vector<std::uint8_t> stack = p.reader->ReadStack<std::uint8_t>(0);
    SpaceCodeOptions whole, off;
    whole.sub_stripe = false;
    off.fallback = false;
    const int w = rf.camera.width, h = rf.camera.height;
    p.whole = DecodeSpaceCode(stack.data(), w, h, rf.sequence, 255.0, scan, whole);
    p.sub = DecodeSpaceCode(stack.data(), w, h, rf.sequence, 255.0, scan, SpaceCodeOptions());
    p.no_fallback = DecodeSpaceCode(stack.data(), w, h, rf.sequence, 255.0, scan, off);
    std::vector<cv::Point2f> corners;
    ASSERT_TRUE(kamino410::FindBoard(p.reader->ReadTexture<std::uint8_t>(0), &corners, &p.board)) << "pose " << k;
    BoardView view = MeasureBoard(kamino410::BoardImage(*p.reader, p.sub), ChessboardSpec(), BoardCalibrationOptions());
    ASSERT_TRUE(view.found) << "pose " << k;
    views.push_back(view);
  }
  const BoardProcamCalibration c = CalibrateProcam(views, {1280, 1024}, {1024, 768}, BoardCalibrationOptions());
  ASSERT_LT(c.projector_rms_px, 0.5);

  std::printf("%s\n", "pose  board px  fits  homography RMS u / v px (whole-stripe)   whole-stripe within 5 mm  "
                      "default keeps  (no fallback)  fell back  median / p90 mm off, default vs whole-stripe");
  for (int k = 0; k < 5; ++k) {
    Pose& p = poses[std::size_t(k)];
    const Residual fits = HomographyResidual(p.sub, p.board, false), whole = HomographyResidual(p.whole, p.board, true);
    // Each pixel's point, triangulated with the recomputed calibration.
    auto point = [&](const SpaceCodeResult& r, int x, int y) -> std::optional<Eigen::Vector3d> {
      const std::size_t i = std::size_t(y) * std::size_t(r.width) + std::size_t(x);
      if (r.mask[i] != kRangeValid) return std::nullopt;
      return TriangulateRays(c.camera.PixelToRay(Eigen::Vector2d(x, y)), c.projector, c.camera_from_projector,
                             Eigen::Vector2d(r.coordinate[0][i], r.coordinate[1][i]));
    };
    // The board's plane from the fine and wide fits' points, fitted again to
    // those within 5 mm of the first.
    Eigen::Vector3d mean = Eigen::Vector3d::Zero(), normal = Eigen::Vector3d::UnitZ();
    for (int pass = 0; pass < 2; ++pass) {
      std::vector<Eigen::Vector3d> pts;
      for (int y = 0; y < p.sub.height; ++y) {
        for (int x = 0; x < p.sub.width; ++x) {
          const std::size_t i = std::size_t(y) * std::size_t(p.sub.width) + std::size_t(x);
          if (!p.board.at<std::uint8_t>(y, x) || !IsFit(p.sub, i)) continue;
          const auto q = point(p.sub, x, y);
          if (q && (pass == 0 || std::abs((*q - mean).dot(normal)) <= 5)) pts.push_back(*q);
        }
      }
      ASSERT_GT(pts.size(), 10000u) << "pose " << k;
      Eigen::Vector3d m = Eigen::Vector3d::Zero();
      for (const Eigen::Vector3d& q : pts) m += q / double(pts.size());
      Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
      for (const Eigen::Vector3d& q : pts) scatter += (q - m) * (q - m).transpose();
      mean = m;
      normal = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter).eigenvectors().col(0);
    }
    // A point's distance along its camera ray to where the ray meets the plane.
    auto off = [&](const Eigen::Vector3d& q) {
      const Eigen::Vector3d ray = q.normalized();
      const Eigen::Vector3d truth = ray * (mean.dot(normal) / ray.dot(normal));
      return (q - truth).norm();
    };
    std::int64_t board_pixels = 0, right = 0, kept = 0, kept_without = 0, fell_back = 0;
    std::vector<double> fallback_errors, whole_errors;
    for (int y = 0; y < p.sub.height; ++y) {
      for (int x = 0; x < p.sub.width; ++x) {
        if (!p.board.at<std::uint8_t>(y, x)) continue;
        ++board_pixels;
        const std::size_t i = std::size_t(y) * std::size_t(p.sub.width) + std::size_t(x);
        const auto w = point(p.whole, x, y), s = point(p.sub, x, y);
        if (w && off(*w) <= 5) {
          ++right;
          kept += p.sub.mask[i] == kRangeValid;
          kept_without += p.no_fallback.mask[i] == kRangeValid;
        }
        if (w && s && p.sub.estimate[i] >= std::uint8_t(RangeEstimate::kNoiseFit)) {
          ++fell_back;
          fallback_errors.push_back(off(*s));
          whole_errors.push_back(off(*w));
        }
      }
    }
    std::int64_t fit_count = 0;
    for (std::size_t i = 0; i < p.sub.mask.size(); ++i) fit_count += IsFit(p.sub, i) && p.board.data[i];
    const double median = Quantile(fallback_errors, 0.5), p90 = Quantile(fallback_errors, 0.9);
    const double whole_median = Quantile(whole_errors, 0.5), whole_p90 = Quantile(whole_errors, 0.9);
    std::printf("%s\n", fmt::format("{:>4}  {:>8}  {:>6}  {:.3f} / {:.3f} ({:.3f} / {:.3f})  {:>25}  {:>6.2f}%  ({:.2f}%)  {:>9}  "
                                    "{:.2f} / {:.2f} vs {:.2f} / {:.2f}",
                                    k, board_pixels, fit_count, fits.u, fits.v, whole.u, whole.v, right,
                                    100.0 * double(kept) / double(right), 100.0 * double(kept_without) / double(right),
                                    fell_back, median, p90, whole_median, whole_p90)
                            .c_str());
    EXPECT_LT(fits.u, 0.25) << "pose " << k;
    EXPECT_LT(fits.v, 0.25) << "pose " << k;
    EXPECT_LT(fits.u, 0.6 * whole.u) << "pose " << k;
    EXPECT_LT(fits.v, 0.6 * whole.v) << "pose " << k;
    EXPECT_GE(kept, right * 99 / 100) << "pose " << k;
    EXPECT_GT(fell_back, 1000) << "pose " << k << ": the case must need the fallbacks";
    EXPECT_LE(median, whole_median) << "pose " << k;
    EXPECT_LE(p90, whole_p90) << "pose " << k;
  }
}

}  // namespace
}  // namespace polescan
