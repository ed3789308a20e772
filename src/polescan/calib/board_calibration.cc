#include "polescan/calib/board_calibration.h"

#include <cmath>
#include <limits>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "polescan/calib/texture_grey.h"
#include "polescan/util/error.h"

namespace polescan {

bool ChessboardSpec::Check(std::string* why) const {
  if (inner_columns < 2 || inner_rows < 2 || inner_columns == inner_rows) {
    if (why) *why = "the board needs at least 2 x 2 inner corners, and unequal counts (to fix its orientation)";
    return false;
  }
  if (!(square_mm > 0)) {
    if (why) *why = "square_mm must be > 0";
    return false;
  }
  return true;
}

Eigen::Vector3d ChessboardSpec::Corner(int k) const {
  return Eigen::Vector3d(square_mm * (k % inner_columns), square_mm * (k / inner_columns), 0);
}

bool BoardCalibrationOptions::Check(std::string* why) const {
  if (window_px < 3 || window_px > 500) {
    if (why) *why = "window_px must be in 3..500";
    return false;
  }
  if (min_window_pixels < 8) {
    if (why) *why = "min_window_pixels must be >= 8";
    return false;
  }
  if (!(max_window_residual_px > 0)) {
    if (why) *why = "max_window_residual_px must be > 0";
    return false;
  }
  return true;
}

int BoardView::usable_count() const {
  int n = 0;
  for (bool u : usable) n += u;
  return n;
}

BoardView MeasureBoard(const RangeImage& image, const ChessboardSpec& board, const BoardCalibrationOptions& options) {
  std::string why;
  if (!board.Check(&why)) throw InputError("board: " + why);
  if (!options.Check(&why)) throw InputError("board calibration options: " + why);
  const int u_axis = image.AxisIndex(PatternAxis::kU), v_axis = image.AxisIndex(PatternAxis::kV);
  if (u_axis < 0 || v_axis < 0) throw InputError("rangefinder " + image.id + ": board calibration needs both projector axes coded");
  BoardView view;
  view.id = image.id;
  const cv::Mat grey = GreyTexture(image);
  std::vector<cv::Point2f> corners;
  const cv::Size pattern(board.inner_columns, board.inner_rows);
  view.found = cv::findChessboardCorners(grey, pattern, corners, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
  if (!view.found) return view;
  cv::cornerSubPix(grey, corners, cv::Size(5, 5), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.01));
  const std::size_t count = corners.size();
  view.camera_px.resize(count);
  view.projector_px.assign(count, Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN()));
  view.usable.assign(count, false);
  view.window_residual_px.assign(count, std::numeric_limits<double>::quiet_NaN());
  for (std::size_t k = 0; k < count; ++k) {
    const cv::Point2f c = corners[k];
    view.camera_px[k] = Eigen::Vector2d(c.x, c.y);
    std::vector<cv::Point2f> from, to;
    const int x0 = std::max(0, int(std::floor(c.x)) - options.window_px);
    const int x1 = std::min(image.width - 1, int(std::ceil(c.x)) + options.window_px);
    const int y0 = std::max(0, int(std::floor(c.y)) - options.window_px);
    const int y1 = std::min(image.height - 1, int(std::ceil(c.y)) + options.window_px);
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        const std::size_t i = std::size_t(y) * std::size_t(image.width) + std::size_t(x);
        const float pu = image.projector_px[std::size_t(u_axis)][i], pv = image.projector_px[std::size_t(v_axis)][i];
        if (!std::isfinite(pu) || !std::isfinite(pv)) continue;
        // Relative to the corner: better conditioned.
        from.emplace_back(float(x - c.x), float(y - c.y));
        to.emplace_back(pu, pv);
      }
    }
    if (int(from.size()) < options.min_window_pixels) continue;
    const cv::Mat h = cv::findHomography(from, to, 0);
    if (h.empty()) continue;
    std::vector<cv::Point2f> mapped;
    cv::perspectiveTransform(from, mapped, h);
    double sum2 = 0;
    for (std::size_t j = 0; j < from.size(); ++j) {
      sum2 += std::pow(mapped[j].x - to[j].x, 2) + std::pow(mapped[j].y - to[j].y, 2);
    }
    const double residual = std::sqrt(sum2 / double(from.size()));
    view.window_residual_px[k] = residual;
    if (residual > options.max_window_residual_px) continue;
    // The corner itself is the window's origin.
    const double w = h.at<double>(2, 2);
    view.projector_px[k] = Eigen::Vector2d(h.at<double>(0, 2) / w, h.at<double>(1, 2) / w);
    view.usable[k] = true;
  }
  return view;
}

namespace {

CameraModel FromOpenCv(const cv::Mat& k, const cv::Mat& d, const Eigen::Vector2i& size) {
  CameraModel m;
  m.width = size.x();
  m.height = size.y();
  m.fx = k.at<double>(0, 0);
  m.fy = k.at<double>(1, 1);
  m.cx = k.at<double>(0, 2);
  m.cy = k.at<double>(1, 2);
  m.skew = k.at<double>(0, 1);
  for (int i = 0; i < 5; ++i) m.distortion[std::size_t(i)] = i < int(d.total()) ? d.at<double>(i) : 0.0;
  return m;
}

}  // namespace

BoardProcamCalibration CalibrateProcam(const std::vector<BoardView>& views, const ChessboardSpec& board,
                                  const Eigen::Vector2i& camera_size, const Eigen::Vector2i& projector_size,
                                  const BoardCalibrationOptions& options) {
  std::string why;
  if (!board.Check(&why)) throw InputError("board: " + why);
  const int n = board.inner_columns * board.inner_rows;
  // Views used: board found; in each, the corners usable in the projector.
  std::vector<std::vector<cv::Point3f>> object_all, object_projector;
  std::vector<std::vector<cv::Point2f>> camera_all, camera_common, projector_common;
  std::string skipped;
  for (const BoardView& v : views) {
    if (!v.found || int(v.camera_px.size()) != n) {
      skipped += (skipped.empty() ? "" : ", ") + v.id + " (board not found)";
      continue;
    }
    std::vector<cv::Point3f> all, common;
    std::vector<cv::Point2f> cam_all, cam_common, proj_common;
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector3d p = board.Corner(k);
      const cv::Point3f o(float(p.x()), float(p.y()), float(p.z()));
      all.push_back(o);
      cam_all.emplace_back(float(v.camera_px[std::size_t(k)].x()), float(v.camera_px[std::size_t(k)].y()));
      if (v.usable[std::size_t(k)]) {
        common.push_back(o);
        cam_common.push_back(cam_all.back());
        proj_common.emplace_back(float(v.projector_px[std::size_t(k)].x()), float(v.projector_px[std::size_t(k)].y()));
      }
    }
    if (int(common.size()) < n / 2) {
      skipped += (skipped.empty() ? "" : ", ") + v.id + " (" + std::to_string(common.size()) + " of " +
                 std::to_string(n) + " corners decoded in the projector)";
      continue;
    }
    object_all.push_back(all);
    camera_all.push_back(cam_all);
    object_projector.push_back(common);
    camera_common.push_back(cam_common);
    projector_common.push_back(proj_common);
  }
  if (object_all.size() < 3) {
    throw InputError("board calibration: " + std::to_string(object_all.size()) +
                     " usable views, at least 3 needed" + (skipped.empty() ? "" : "; unusable: " + skipped));
  }
  const int flags = options.estimate_k3 ? 0 : cv::CALIB_FIX_K3;
  cv::Mat camera_k, camera_d, projector_k, projector_d;
  std::vector<cv::Mat> rvecs, tvecs;
  BoardProcamCalibration out;
  out.camera_rms_px = cv::calibrateCamera(object_all, camera_all, cv::Size(camera_size.x(), camera_size.y()), camera_k,
                                          camera_d, rvecs, tvecs, flags);
  out.projector_rms_px = cv::calibrateCamera(object_projector, projector_common,
                                             cv::Size(projector_size.x(), projector_size.y()), projector_k,
                                             projector_d, rvecs, tvecs, flags);
  cv::Mat r, t, e, f;
  out.stereo_rms_px = cv::stereoCalibrate(object_projector, camera_common, projector_common, camera_k, camera_d,
                                          projector_k, projector_d, cv::Size(camera_size.x(), camera_size.y()), r, t,
                                          e, f, cv::CALIB_FIX_INTRINSIC);
  out.camera = FromOpenCv(camera_k, camera_d, camera_size);
  out.projector = FromOpenCv(projector_k, projector_d, projector_size);
  // OpenCV's R, T map camera coordinates into the projector's.
  Eigen::Matrix3d rotation;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) rotation(i, j) = r.at<double>(i, j);
  }
  const Rigid3d projector_from_camera(rotation, Eigen::Vector3d(t.at<double>(0), t.at<double>(1), t.at<double>(2)));
  out.camera_from_projector = projector_from_camera.Inverse();
  out.views = int(object_all.size());
  for (const auto& v : object_projector) out.corners += int(v.size());
  return out;
}

}  // namespace polescan
