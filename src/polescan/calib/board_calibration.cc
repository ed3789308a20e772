#include "polescan/calib/board_calibration.h"

#include <cmath>
#include <limits>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "polescan/calib/texture_grey.h"
#include "polescan/calib/cylinder_target.h"
#include "polescan/util/error.h"
#include "polescan/util/json.h"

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

bool CharucoBoardSpec::Check(std::string* why) const {
  if (columns < 3 || rows < 3 || !(square_mm > 0) || !(marker_fraction > 0.2 && marker_fraction < 0.95) ||
      columns * rows / 2 > 1000) {
    if (why) *why = "a board needs at least 3 x 3 squares of positive size, marker_fraction in (0.2, 0.95), at most 1000 markers";
    return false;
  }
  return true;
}

ChartSpec CharucoBoardSpec::chart() const {
  ChartSpec c;
  c.columns = columns;
  c.rows = rows;
  c.square_s_mm = c.square_t_mm = square_mm;
  c.marker_fraction = marker_fraction;
  return c;
}

Eigen::Vector3d CharucoBoardSpec::CornerPoint(int id) const {
  return Eigen::Vector3d(square_mm * (id % columns), square_mm * (id / columns), 0);
}

CharucoBoardSpec LoadBoardTarget(const std::string& path) {
  const JsonDocument doc = JsonDocument::Load(path);
  const JsonField root = doc.root();
  root.RejectUnknownKeys({"format_name", "format_version", "target_id", "description", "kind", "square_mm", "chart"});
  CheckTargetFormat(root, "board");
  CharucoBoardSpec b;
  b.target_id = root["target_id"].String();
  b.square_mm = root["square_mm"].NumberIn(1, 1e4);
  const JsonField chart = root["chart"];
  chart.RejectUnknownKeys({"dictionary", "columns", "rows", "marker_fraction"});
  chart["dictionary"].OneOf({"DICT_4X4_1000"});
  b.columns = int(chart["columns"].IntegerIn(3, 1000));
  b.rows = int(chart["rows"].IntegerIn(3, 1000));
  b.marker_fraction = chart["marker_fraction"].NumberIn(0.2, 0.95);
  std::string why;
  if (!b.Check(&why)) throw InputError(path + ": " + why);
  return b;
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

namespace {

// The projector position of a camera-pixel corner: a homography fitted, over
// the window around it, to the decoded projector coordinates of the camera
// pixels. False when the window has too few decoded pixels or the fit is poor.
bool ProjectorAtCorner(const RangeImage& image, int u_axis, int v_axis, const Eigen::Vector2d& corner,
                       const BoardCalibrationOptions& options, Eigen::Vector2d* projector_px, double* residual) {
  const double cx = corner.x(), cy = corner.y();
  std::vector<cv::Point2f> from, to;
  const int x0 = std::max(0, int(std::floor(cx)) - options.window_px);
  const int x1 = std::min(image.width - 1, int(std::ceil(cx)) + options.window_px);
  const int y0 = std::max(0, int(std::floor(cy)) - options.window_px);
  const int y1 = std::min(image.height - 1, int(std::ceil(cy)) + options.window_px);
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      const std::size_t i = std::size_t(y) * std::size_t(image.width) + std::size_t(x);
      const float pu = image.projector_px[std::size_t(u_axis)][i], pv = image.projector_px[std::size_t(v_axis)][i];
      if (!std::isfinite(pu) || !std::isfinite(pv)) continue;
      // Sub-stripe points only (where the image says which points are).
      if (!image.estimate.empty() && !image.IsSubStripe(i)) continue;
      // Relative to the corner: better conditioned.
      from.emplace_back(float(x - cx), float(y - cy));
      to.emplace_back(pu, pv);
    }
  }
  if (int(from.size()) < options.min_window_pixels) return false;
  const cv::Mat h = cv::findHomography(from, to, 0);
  if (h.empty()) return false;
  std::vector<cv::Point2f> mapped;
  cv::perspectiveTransform(from, mapped, h);
  double sum2 = 0;
  for (std::size_t j = 0; j < from.size(); ++j) {
    sum2 += std::pow(mapped[j].x - to[j].x, 2) + std::pow(mapped[j].y - to[j].y, 2);
  }
  *residual = std::sqrt(sum2 / double(from.size()));
  if (*residual > options.max_window_residual_px) return false;
  // The corner itself is the window's origin.
  const double w = h.at<double>(2, 2);
  *projector_px = Eigen::Vector2d(h.at<double>(0, 2) / w, h.at<double>(1, 2) / w);
  return true;
}

// Fills the projector side of every corner of `view` when both axes are coded.
void MeasureProjector(const RangeImage& image, const BoardCalibrationOptions& options, BoardView* view) {
  const std::size_t count = view->camera_px.size();
  view->projector_px.assign(count, Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN()));
  view->usable.assign(count, false);
  view->window_residual_px.assign(count, std::numeric_limits<double>::quiet_NaN());
  const int u_axis = image.AxisIndex(PatternAxis::kU), v_axis = image.AxisIndex(PatternAxis::kV);
  if (u_axis < 0 || v_axis < 0) return;
  for (std::size_t k = 0; k < count; ++k) {
    double residual = 0;
    Eigen::Vector2d p;
    const bool ok = ProjectorAtCorner(image, u_axis, v_axis, view->camera_px[k], options, &p, &residual);
    if (residual > 0) view->window_residual_px[k] = residual;
    if (!ok) continue;
    view->projector_px[k] = p;
    view->usable[k] = true;
  }
}

}  // namespace

BoardView MeasureBoard(const RangeImage& image, const ChessboardSpec& board, const BoardCalibrationOptions& options) {
  std::string why;
  if (!board.Check(&why)) throw InputError("board: " + why);
  if (!options.Check(&why)) throw InputError("board calibration options: " + why);
  if (image.AxisIndex(PatternAxis::kU) < 0 || image.AxisIndex(PatternAxis::kV) < 0) {
    throw InputError("rangefinder " + image.id + ": board calibration needs both projector axes coded");
  }
  BoardView view;
  view.id = image.id;
  const cv::Mat grey = GreyTexture(image);
  std::vector<cv::Point2f> corners;
  const cv::Size pattern(board.inner_columns, board.inner_rows);
  view.found = cv::findChessboardCorners(grey, pattern, corners, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
  if (!view.found) return view;
  cv::cornerSubPix(grey, corners, cv::Size(5, 5), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.01));
  for (std::size_t k = 0; k < corners.size(); ++k) {
    view.camera_px.emplace_back(corners[k].x, corners[k].y);
    view.object_mm.push_back(board.Corner(int(k)));
  }
  MeasureProjector(image, options, &view);
  return view;
}

BoardView MeasureCharucoBoard(const RangeImage& image, const CharucoBoardSpec& board,
                              const BoardCalibrationOptions& options, const CornerDetectionOptions& corner_options) {
  std::string why;
  if (!board.Check(&why)) throw InputError("board: " + why);
  if (!options.Check(&why)) throw InputError("board calibration options: " + why);
  BoardView view;
  view.id = image.id;
  const CornerDetection found = DetectCornersFromMarkers(image, board.chart(), corner_options);
  for (const CornerObservation& c : found.corners) {
    view.camera_px.push_back(c.pixel);
    view.object_mm.push_back(board.CornerPoint(c.id));
  }
  view.found = int(view.camera_px.size()) >= options.min_view_corners;
  MeasureProjector(image, options, &view);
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

BoardProcamCalibration CalibrateProcam(const std::vector<BoardView>& views, const Eigen::Vector2i& camera_size,
                                       const Eigen::Vector2i& projector_size, const BoardCalibrationOptions& options) {
  std::string why;
  if (!options.Check(&why)) throw InputError("board calibration options: " + why);
  // Views used: board found; in each, the corners usable in the projector.
  std::vector<std::vector<cv::Point3f>> object_all, object_projector;
  std::vector<std::vector<cv::Point2f>> camera_all, camera_common, projector_common;
  std::string skipped;
  for (const BoardView& v : views) {
    if (!v.found || int(v.camera_px.size()) < options.min_view_corners) {
      skipped += (skipped.empty() ? "" : ", ") + v.id + " (board not found)";
      continue;
    }
    std::vector<cv::Point3f> all, common;
    std::vector<cv::Point2f> cam_all, cam_common, proj_common;
    for (std::size_t k = 0; k < v.camera_px.size(); ++k) {
      const Eigen::Vector3d& p = v.object_mm[k];
      const cv::Point3f o(float(p.x()), float(p.y()), float(p.z()));
      all.push_back(o);
      cam_all.emplace_back(float(v.camera_px[k].x()), float(v.camera_px[k].y()));
      if (k < v.usable.size() && v.usable[k]) {
        common.push_back(o);
        cam_common.push_back(cam_all.back());
        proj_common.emplace_back(float(v.projector_px[k].x()), float(v.projector_px[k].y()));
      }
    }
    object_all.push_back(all);
    camera_all.push_back(cam_all);
    if (int(common.size()) < std::max(options.min_view_corners, int(all.size()) / 2)) continue;
    object_projector.push_back(common);
    camera_common.push_back(cam_common);
    projector_common.push_back(proj_common);
  }
  if (object_all.size() < 3) {
    std::string used;
    for (const BoardView& v : views) {
      if (v.found && int(v.camera_px.size()) >= options.min_view_corners) used += (used.empty() ? "" : ", ") + v.id;
    }
    throw InputError("board calibration: " + std::to_string(object_all.size()) + " usable views" +
                     (used.empty() ? "" : " (" + used + ")") + ", at least 3 needed" +
                     (skipped.empty() ? "" : "; unusable: " + skipped));
  }
  const int flags = options.estimate_k3 ? 0 : cv::CALIB_FIX_K3;
  cv::Mat camera_k, camera_d, projector_k, projector_d;
  std::vector<cv::Mat> rvecs, tvecs;
  BoardProcamCalibration out;
  out.camera_rms_px = cv::calibrateCamera(object_all, camera_all, cv::Size(camera_size.x(), camera_size.y()), camera_k,
                                          camera_d, rvecs, tvecs, flags);
  out.camera = FromOpenCv(camera_k, camera_d, camera_size);
  out.views = int(object_all.size());
  for (const auto& v : object_all) out.corners += int(v.size());
  if (object_projector.size() < 3) return out;  // the camera alone
  out.has_projector = true;
  out.projector_rms_px = cv::calibrateCamera(object_projector, projector_common,
                                             cv::Size(projector_size.x(), projector_size.y()), projector_k,
                                             projector_d, rvecs, tvecs, flags);
  cv::Mat r, t, e, f;
  out.stereo_rms_px = cv::stereoCalibrate(object_projector, camera_common, projector_common, camera_k, camera_d,
                                          projector_k, projector_d, cv::Size(camera_size.x(), camera_size.y()), r, t,
                                          e, f, cv::CALIB_FIX_INTRINSIC);
  out.projector = FromOpenCv(projector_k, projector_d, projector_size);
  // OpenCV's R, T map camera coordinates into the projector's.
  Eigen::Matrix3d rotation;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) rotation(i, j) = r.at<double>(i, j);
  }
  const Rigid3d projector_from_camera(rotation, Eigen::Vector3d(t.at<double>(0), t.at<double>(1), t.at<double>(2)));
  out.camera_from_projector = projector_from_camera.Inverse();
  out.projector_corners = 0;
  for (const auto& v : object_projector) out.projector_corners += int(v.size());
  return out;
}

}  // namespace polescan
