// Procam calibration of the real kamino410/procam-calibration captures (5 poses
// of a 9 x 7 chessboard with 75 mm squares, about 3.4 m away), recomputed from
// the captures because the calibration shipped with them is wrong; then the
// board triangulated with it, decoded whole-stripe and sub-stripe. The data
// lives outside the project; the test skips when it is absent.
#include <cmath>
#include <filesystem>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>
#include <gtest/gtest.h>

#include "polescan/bundle/capture_bundle.h"
#include "polescan/calib/board_calibration.h"
#include "polescan/decode/space_code.h"
#include "polescan/geometry/triangulation.h"
#include "tests/kamino410.h"

namespace polescan {
namespace {

namespace fs = std::filesystem;

double PlaneRms(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : points) mean += p / double(points.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : points) scatter += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(scatter);
  return std::sqrt(std::max(0.0, solver.eigenvalues()(0)) / double(points.size()));
}

TEST(CalibKamino410, RecomputedProcamCalibrationAndBoardFlatness) {
  const std::string data = kamino410::FindData();
  if (data.empty()) GTEST_SKIP() << "kamino410/procam-calibration data not found: real procam calibration not tested";
  const fs::path work = fs::path(::testing::TempDir()) / "calib_kamino410";
  fs::remove_all(work);
  fs::create_directories(work);
  const ChessboardSpec board;  // 9 x 7 inner corners, 75 mm
  const BoardCalibrationOptions options;
  const std::vector<ScanGeometry> scan = kamino410::ScanGeometries();
  struct Pose {
    std::unique_ptr<CaptureReader> reader;
    SpaceCodeResult sub, whole;
    BoardView view;
  };
  std::vector<Pose> poses(5);
  std::vector<BoardView> views;
  for (int k = 0; k < 5; ++k) {
    const ImportOptions import = kamino410::ImportPose(data, work, k);
    RunImport(import);
    Pose& p = poses[std::size_t(k)];
    p.reader = std::make_unique<CaptureReader>(import.out_path);
    const RangefinderCapture& rf = p.reader->rangefinder(0);
    const std::vector<std::uint8_t> stack = p.reader->ReadStack<std::uint8_t>(0);
    SpaceCodeOptions whole;
    whole.sub_stripe = false;
    p.sub = DecodeSpaceCode(stack.data(), rf.camera.width, rf.camera.height, rf.sequence, 255.0, scan, SpaceCodeOptions());
    p.whole = DecodeSpaceCode(stack.data(), rf.camera.width, rf.camera.height, rf.sequence, 255.0, scan, whole);
    p.view = MeasureBoard(kamino410::BoardImage(*p.reader, p.sub), board, options);
    p.view.id = "pose " + std::to_string(k);
    ASSERT_TRUE(p.view.found) << "pose " << k;
    views.push_back(p.view);
  }
  const BoardProcamCalibration c = CalibrateProcam(views, {1280, 1024}, {1024, 768}, options);
  std::printf("recomputed calibration from %d views, %d corners: camera RMS %.3f px, projector RMS %.3f px, "
              "stereo RMS %.3f px; camera f %.1f %.1f c %.1f %.1f; projector f %.1f %.1f c %.1f %.1f; baseline %.1f mm\n",
              c.views, c.corners, c.camera_rms_px, c.projector_rms_px, c.stereo_rms_px, c.camera.fx, c.camera.fy,
              c.camera.cx, c.camera.cy, c.projector.fx, c.projector.fy, c.projector.cx, c.projector.cy,
              c.camera_from_projector.translation.norm());
  EXPECT_LT(c.camera_rms_px, 0.5);
  EXPECT_LT(c.projector_rms_px, 0.5);

  std::vector<double> spacing;
  for (int k = 0; k < 5; ++k) {
    const Pose& p = poses[std::size_t(k)];
    // Adjacent corners, triangulated camera ray against projector ray.
    std::vector<std::optional<Eigen::Vector3d>> corner(p.view.camera_px.size());
    for (std::size_t j = 0; j < corner.size(); ++j) {
      if (!p.view.usable[j]) continue;
      corner[j] = TriangulateRays(c.camera.PixelToRay(p.view.camera_px[j]), c.projector, c.camera_from_projector,
                                  p.view.projector_px[j]);
    }
    std::vector<double> pose_spacing;
    for (int row = 0; row < board.inner_rows; ++row) {
      for (int col = 0; col < board.inner_columns; ++col) {
        const std::size_t j = std::size_t(row * board.inner_columns + col);
        if (col + 1 < board.inner_columns && corner[j] && corner[j + 1]) pose_spacing.push_back((*corner[j] - *corner[j + 1]).norm());
        const std::size_t below = j + std::size_t(board.inner_columns);
        if (row + 1 < board.inner_rows && corner[j] && corner[below]) pose_spacing.push_back((*corner[j] - *corner[below]).norm());
      }
    }
    spacing.insert(spacing.end(), pose_spacing.begin(), pose_spacing.end());
    // The board's flatness from every decoded pixel inside its corners.
    cv::Mat mask;
    std::vector<cv::Point2f> cv_corners;
    ASSERT_TRUE(kamino410::FindBoard(p.reader->ReadTexture<std::uint8_t>(0), &cv_corners, &mask));
    auto flatness = [&](const SpaceCodeResult& r, bool fits_only, double* depth) {
      std::vector<Eigen::Vector3d> points;
      for (int y = 0; y < r.height; ++y) {
        for (int x = 0; x < r.width; ++x) {
          const std::size_t i = std::size_t(y) * std::size_t(r.width) + std::size_t(x);
          // Sub-stripe points only: the codes a pixel falls back to carry a stripe's error.
          if (!mask.at<std::uint8_t>(y, x) || r.mask[i] != kRangeValid ||
              (fits_only && r.estimate[i] > std::uint8_t(RangeEstimate::kNoiseFit))) {
            continue;
          }
          if (auto q = TriangulateRays(c.camera.PixelToRay(Eigen::Vector2d(x, y)), c.projector, c.camera_from_projector,
                                       Eigen::Vector2d(r.coordinate[0][i], r.coordinate[1][i]))) {
            points.push_back(*q);
          }
        }
      }
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (const Eigen::Vector3d& q : points) mean += q / double(points.size());
      *depth = mean.z();
      return PlaneRms(points);
    };
    double depth = 0;
    const double whole_rms = flatness(p.whole, false, &depth);
    const double sub_rms = flatness(p.sub, true, &depth);
    double mean = 0;
    for (double s : pose_spacing) mean += s / double(pose_spacing.size());
    std::printf("pose %d at %.0f mm: %d of 63 corners in the projector, adjacent corners %.2f mm apart on average; "
                "board plane RMS whole-stripe %.2f mm, sub-stripe %.2f mm\n",
                k, depth, p.view.usable_count(), mean, whole_rms, sub_rms);
    EXPECT_LT(sub_rms, 0.6 * whole_rms) << "pose " << k;
    EXPECT_LT(sub_rms, 2.5) << "pose " << k;
  }
  double mean = 0, sd = 0;
  for (double s : spacing) mean += s / double(spacing.size());
  for (double s : spacing) sd += (s - mean) * (s - mean) / double(spacing.size());
  sd = std::sqrt(sd);
  std::printf("adjacent corners over all poses: %.2f +- %.2f mm (true 75) over %zu pairs\n", mean, sd, spacing.size());
  EXPECT_NEAR(mean, 75.0, 1.0);
}

}  // namespace
}  // namespace polescan
