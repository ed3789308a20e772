// polescan-import on a real capture nobody here made: kamino410/procam-calibration
// capture_0 (a 9 x 7 chessboard about 3 m away, 42 images 1280 x 1024, OpenCV
// Gray-code order for a 1024 x 768 projector) with the calibration shipped with
// it. The bundle must validate and decode; the board's decoded projector
// coordinates must be plausible. The shipped calibration is known to be wrong,
// so the metric figures are printed, never asserted.
//
// The data lives outside the project (../shared/data/procam-kamino410); the
// test skips when it is absent. Nothing is copied into the project.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "polescan/bundle/capture_bundle.h"
#include "polescan/geometry/triangulation.h"
#include "polescan/import/import.h"
#include "tests/kamino410.h"

namespace polescan {
namespace {

namespace fs = std::filesystem;

// Least-squares plane through points: RMS of the distances to it.
double PlaneRms(const std::vector<Eigen::Vector3d>& points, Eigen::Vector3d* normal = nullptr) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : points) mean += p;
  mean /= double(points.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : points) scatter += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(scatter);
  if (normal) *normal = solver.eigenvectors().col(0);
  return std::sqrt(std::max(0.0, solver.eigenvalues()(0)) / double(points.size()));
}

TEST(ImportKamino410, Capture0ImportsValidatesAndDecodes) {
  const std::string data = kamino410::FindData();
  if (data.empty()) {
    GTEST_SKIP() << "kamino410/procam-calibration data not found at " POLESCAN_SOURCE_DIR
                    "/../shared/data/procam-kamino410 nor /work/shared/data/procam-kamino410: real-capture import not tested";
  }
  const fs::path work = fs::path(::testing::TempDir()) / "import_kamino410";
  fs::remove_all(work);
  fs::create_directories(work);
  const ImportOptions options = kamino410::ImportPose(data, work, 0);
  const auto start = std::chrono::steady_clock::now();
  const ImportSummary summary = RunImport(options);
  const double import_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(summary.num_frames, 42);
  EXPECT_EQ(summary.width, 1280);
  EXPECT_EQ(summary.height, 1024);
  EXPECT_EQ(summary.rotation_key, "roration");
  const std::vector<Violation> violations = ValidateCaptureBundle(options.out_path);
  for (const Violation& v : violations) ADD_FAILURE() << v.ToString();

  // Decode with the plain whole-stripe decoder.
  const CaptureReader reader(options.out_path);
  const RangefinderCapture& rf = reader.rangefinder(0);
  const int w = rf.camera.width, h = rf.camera.height;
  const auto decode_start = std::chrono::steady_clock::now();
  SpaceCodeOptions whole_stripe;
  whole_stripe.sub_stripe = false;
  const std::vector<std::uint8_t> stack = reader.ReadStack<std::uint8_t>(0);
  const SpaceCodeResult decoded =
      DecodeSpaceCode(stack.data(), w, h, rf.sequence, 255.0, kamino410::ScanGeometries(), whole_stripe);
  const double decode_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - decode_start).count();
  ASSERT_EQ(decoded.coordinate.size(), 2u);  // u, then v
  const std::vector<float>& u = decoded.coordinate[0];
  const std::vector<float>& v = decoded.coordinate[1];
  EXPECT_GT(decoded.valid_pixels, std::int64_t(w) * h / 10);  // the board and its surroundings are lit

  // The board: its 9 x 7 inner corners in the white frame (the texture).
  const ImageU8 texture = reader.ReadTexture<std::uint8_t>(0);
  std::vector<cv::Point2f> corners;
  cv::Mat board;
  const cv::Size pattern(9, 7);
  ASSERT_TRUE(kamino410::FindBoard(texture, &corners, &board)) << "no 9 x 7 chessboard in the white frame";

  // Board pixels: how many decode, and are their codes plausible?
  std::int64_t board_pixels = 0, board_valid = 0;
  std::vector<std::array<double, 4>> samples;  // x, y, u, v
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (!board.at<std::uint8_t>(y, x)) continue;
      ++board_pixels;
      const std::size_t i = std::size_t(y) * w + x;
      if (decoded.mask[i] != kRangeValid) continue;
      ++board_valid;
      samples.push_back({double(x), double(y), double(u[i]), double(v[i])});
    }
  }
  ASSERT_GT(board_pixels, 10000);
  const double board_fraction = double(board_valid) / double(board_pixels);
  EXPECT_GT(board_fraction, 0.9) << "most of the board must decode";
  // Inside the projector, and monotonic: along rows u keeps one direction, along columns v does.
  std::int64_t inside = 0;
  for (const auto& s : samples) inside += s[2] >= 0 && s[2] < 1024 && s[3] >= 0 && s[3] < 768;
  EXPECT_EQ(inside, std::int64_t(samples.size()));
  auto monotonic_fraction = [&](bool along_rows) {
    std::int64_t up = 0, down = 0;
    const std::vector<float>& c = along_rows ? u : v;
    for (int y = 0; y + 1 < h; ++y) {
      for (int x = 0; x + 1 < w; ++x) {
        const int x2 = along_rows ? x + 1 : x, y2 = along_rows ? y : y + 1;
        const std::size_t a = std::size_t(y) * w + x, b = std::size_t(y2) * w + x2;
        if (!board.at<std::uint8_t>(y, x) || !board.at<std::uint8_t>(y2, x2) || decoded.mask[a] != kRangeValid || decoded.mask[b] != kRangeValid) continue;
        up += c[b] > c[a];
        down += c[b] < c[a];
      }
    }
    return double(std::max(up, down)) / double(std::max<std::int64_t>(1, up + down));
  };
  const double u_monotonic = monotonic_fraction(true), v_monotonic = monotonic_fraction(false);
  EXPECT_GT(u_monotonic, 0.98);
  EXPECT_GT(v_monotonic, 0.98);
  // A flat board maps to the projector by a homography; over the board an
  // affine fit leaves residuals of a few projector pixels at most.
  Eigen::MatrixXd a(samples.size(), 3);
  Eigen::VectorXd bu(samples.size()), bv(samples.size());
  for (std::size_t k = 0; k < samples.size(); ++k) {
    a.row(Eigen::Index(k)) << samples[k][0], samples[k][1], 1.0;
    bu(Eigen::Index(k)) = samples[k][2];
    bv(Eigen::Index(k)) = samples[k][3];
  }
  const Eigen::Vector3d fit_u = a.colPivHouseholderQr().solve(bu), fit_v = a.colPivHouseholderQr().solve(bv);
  const double rms_u = std::sqrt((a * fit_u - bu).squaredNorm() / double(samples.size()));
  const double rms_v = std::sqrt((a * fit_v - bv).squaredNorm() / double(samples.size()));
  EXPECT_LT(rms_u, 3.0);
  EXPECT_LT(rms_v, 3.0);

  // Whole-stripe triangulation with the shipped calibration: figures only.
  const CameraModel& projector = rf.projector.lens;
  // Rays against rays (both codes), and rays against the projector's row light
  // planes (the v code alone, as a slit scanner would; this calibration puts
  // the projector 620 mm below the camera, so rows carry the baseline).
  std::vector<Eigen::Vector3d> ray_points, plane_points;
  std::vector<double> gaps;
  for (const auto& s : samples) {
    const Eigen::Vector3d ray = rf.camera.PixelToRay(Eigen::Vector2d(s[0], s[1]));
    double gap = 0;
    if (auto p = TriangulateRays(ray, projector, rf.camera_from_projector, Eigen::Vector2d(s[2], s[3]), &gap)) {
      ray_points.push_back(*p);
      gaps.push_back(gap);
    }
    if (auto p = IntersectRayPlane(ray, ProjectorLightPlane(projector, rf.camera_from_projector, false, s[3]))) {
      plane_points.push_back(*p);
    }
  }
  ASSERT_GT(ray_points.size(), samples.size() / 2);
  std::sort(gaps.begin(), gaps.end());
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : ray_points) centroid += p;
  centroid /= double(ray_points.size());
  const double ray_rms = PlaneRms(ray_points);
  const double plane_rms = plane_points.size() > 3 ? PlaneRms(plane_points) : NAN;
  Eigen::Vector3d plane_centroid = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : plane_points) plane_centroid += p / double(plane_points.size());
  // Adjacent corners (75 mm apart on the board), triangulated through the nearest pixel's codes.
  std::vector<double> spacing, plane_spacing;
  auto corner_points = [&](const cv::Point2f& c) -> std::pair<std::optional<Eigen::Vector3d>, std::optional<Eigen::Vector3d>> {
    const int x = int(std::lround(c.x)), y = int(std::lround(c.y));
    const std::size_t i = std::size_t(y) * w + x;
    if (decoded.mask[i] != kRangeValid) return {};
    const Eigen::Vector3d ray = rf.camera.PixelToRay(Eigen::Vector2d(c.x, c.y));
    return {TriangulateRays(ray, projector, rf.camera_from_projector, Eigen::Vector2d(u[i], v[i])),
            IntersectRayPlane(ray, ProjectorLightPlane(projector, rf.camera_from_projector, false, v[i]))};
  };
  for (int row = 0; row < pattern.height; ++row) {
    for (int col = 0; col + 1 < pattern.width; ++col) {
      const auto p = corner_points(corners[std::size_t(row * pattern.width + col)]);
      const auto q = corner_points(corners[std::size_t(row * pattern.width + col + 1)]);
      if (p.first && q.first) spacing.push_back((*p.first - *q.first).norm());
      if (p.second && q.second) plane_spacing.push_back((*p.second - *q.second).norm());
    }
  }
  auto mean = [](const std::vector<double>& values) {
    double sum = 0;
    for (double x : values) sum += x;
    return values.empty() ? NAN : sum / double(values.size());
  };

  const std::string report = fmt::format(
      "kamino410 capture_0: import {:.2f} s, bundle {:.1f} MB ({:.1f} MB of frames stored in {:.1f} MB); "
      "whole-stripe decode {:.2f} s: {} of {} pixels valid ({:.1f}%); board {} pixels, {:.1f}% decoded, "
      "u monotonic along rows {:.2f}%, v along columns {:.2f}%, affine-fit residual u {:.2f} v {:.2f} projector px\n"
      "  shipped calibration, ray-ray triangulation: board centroid ({:.0f}, {:.0f}, {:.0f}) mm, plane-fit RMS {:.2f} mm "
      "over {} points, median ray gap {:.2f} mm; adjacent corners {:.1f} mm apart on average "
      "(board: 75 mm) over {} pairs\n"
      "  shipped calibration, row light planes (v code only): board centroid ({:.0f}, {:.0f}, {:.0f}) mm, plane-fit RMS "
      "{:.2f} mm over {} points, adjacent corners {:.1f} mm apart on average",
      import_s, summary.bundle_bytes / 1e6, summary.storage.logical_bytes / 1e6, summary.storage.stored_bytes / 1e6,
      decode_s, decoded.valid_pixels, std::int64_t(w) * h, 100.0 * decoded.valid_pixels / (double(w) * h), board_pixels,
      100 * board_fraction, 100 * u_monotonic, 100 * v_monotonic, rms_u, rms_v, centroid.x(), centroid.y(),
      centroid.z(), ray_rms, ray_points.size(), gaps[gaps.size() / 2], mean(spacing), spacing.size(), plane_centroid.x(), plane_centroid.y(), plane_centroid.z(),
      plane_rms, plane_points.size(), mean(plane_spacing));
  std::cout << report << std::endl;
  RecordProperty("figures", report);
  fs::remove_all(work);  // 32 MB of bundle
}

}  // namespace
}  // namespace polescan
