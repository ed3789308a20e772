#include "polescan/calib/target_corners.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>

#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>

#include "polescan/calib/texture_grey.h"
#include "polescan/util/error.h"

namespace polescan {

bool CornerDetectionOptions::Check(std::string* why) const {
  if (min_window_px < 1 || max_window_px < min_window_px || max_window_px > 20) {
    *why = "corner windows must satisfy 1 <= min_window_px <= max_window_px <= 20";
    return false;
  }
  if (!(window_margin_fraction > 0 && window_margin_fraction <= 1.5) || !(max_shift_px > 0) ||
      !(max_disagreement_px > 0) || !(min_quadrant_contrast >= 0 && min_quadrant_contrast < 1) ||
      !(max_view_angle_deg > 0 && max_view_angle_deg < 90)) {
    *why = "corner detection thresholds out of range";
    return false;
  }
  return true;
}

namespace {

// Maps a chart offset (ds, dt) from a corner, mm, to an image point.
using ChartToImage = std::function<Eigen::Vector2d(double ds, double dt)>;

double Bilinear(const cv::Mat& grey, const Eigen::Vector2d& p) {
  const double x = std::clamp(p.x(), 0.0, double(grey.cols - 1) - 1e-9);
  const double y = std::clamp(p.y(), 0.0, double(grey.rows - 1) - 1e-9);
  const int x0 = int(x), y0 = int(y);
  const double fx = x - x0, fy = y - y0;
  const auto at = [&](int yy, int xx) { return double(grey.at<std::uint8_t>(yy, xx)); };
  return (1 - fy) * ((1 - fx) * at(y0, x0) + fx * at(y0, x0 + 1)) + fy * ((1 - fx) * at(y0 + 1, x0) + fx * at(y0 + 1, x0 + 1));
}

enum class Refined { kOk, kTooSmall, kBadPattern };

// Refines the corner (row, column) of the chart predicted by `map`; fills `pixel`.
Refined RefineCorner(const cv::Mat& grey, const ChartSpec& chart, int row, int column, const ChartToImage& map,
                     const CornerDetectionOptions& o, Eigen::Vector2d* pixel) {
  const Eigen::Vector2d predicted = map(0, 0);
  const double margin = chart.margin_mm();
  double margin_px = 1e9;
  for (const auto& d : {Eigen::Vector2d(margin, 0), Eigen::Vector2d(-margin, 0), Eigen::Vector2d(0, margin),
                        Eigen::Vector2d(0, -margin)}) {
    margin_px = std::min(margin_px, (map(d.x(), d.y()) - predicted).norm());
  }
  const int w = std::min(o.max_window_px, int(std::floor(o.window_margin_fraction * margin_px)));
  if (w < o.min_window_px) return Refined::kTooSmall;
  if (!(predicted.x() - w - 2 >= 0 && predicted.y() - w - 2 >= 0 && predicted.x() + w + 2 <= grey.cols - 1 &&
        predicted.y() + w + 2 <= grey.rows - 1)) {
    return Refined::kTooSmall;
  }
  // The quadrants: square (row - 1 + a, column - 1 + b) lies at offsets of
  // sign (2b - 1, 2a - 1); it is black when its row + column is even.
  double white = 0, black = 0;
  for (int a = 0; a < 2; ++a) {
    for (int b = 0; b < 2; ++b) {
      const bool is_black = ((row - 1 + a) + (column - 1 + b)) % 2 == 0;
      double sum = 0;
      for (double f : {0.35, 0.7}) sum += Bilinear(grey, map((2 * b - 1) * f * margin, (2 * a - 1) * f * margin));
      (is_black ? black : white) += sum / 4;
    }
  }
  if (white - black < o.min_quadrant_contrast * 255.0) return Refined::kBadPattern;
  std::vector<cv::Point2f> point{cv::Point2f(float(predicted.x()), float(predicted.y()))};
  cv::cornerSubPix(grey, point, cv::Size(w, w), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 0.001));
  const Eigen::Vector2d refined(point[0].x, point[0].y);
  if (!refined.allFinite() || (refined - predicted).norm() > std::min(o.max_shift_px, 0.75 * w)) return Refined::kBadPattern;
  *pixel = refined;
  return Refined::kOk;
}

void CheckInputs(const RangeImage& image, const CornerDetectionOptions& options) {
  std::string why;
  if (!options.Check(&why)) throw InputError("corner detection options: " + why);
  if (image.texture.empty()) throw InputError("rangefinder " + image.id + ": no texture");
}

}  // namespace

CornerDetection DetectCornersFromMarkers(const RangeImage& image, const ChartSpec& chart,
                                         const CornerDetectionOptions& options) {
  CheckInputs(image, options);
  if (chart.columns < 2 || chart.rows < 2 || !(chart.square_s_mm > 0) || !(chart.square_t_mm > 0) ||
      chart.num_markers() > 1000) {
    throw InputError("chart: at least 2 x 2 squares of positive size and at most 1000 markers");
  }
  const cv::Mat grey = GreyTexture(image);
  const cv::Ptr<cv::aruco::Dictionary> dictionary = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_1000);
  cv::Ptr<cv::aruco::DetectorParameters> parameters = cv::aruco::DetectorParameters::create();
  std::vector<std::vector<cv::Point2f>> marker_corners;
  std::vector<int> ids;
  cv::aruco::detectMarkers(grey, dictionary, marker_corners, ids, parameters);

  CornerDetection out;
  std::map<int, int> times_seen;
  for (int id : ids) ++times_seen[id];
  std::map<int, std::vector<Eigen::Vector2d>> candidates;  // corner id -> refined positions, one per marker
  for (std::size_t k = 0; k < ids.size(); ++k) {
    int row = 0, column = 0;
    if (times_seen[ids[k]] != 1 || !chart.SquareOfMarker(ids[k], &row, &column)) {
      ++out.markers_rejected;
      continue;
    }
    ++out.markers_found;
    const std::vector<Eigen::Vector2d> on_chart = chart.MarkerCornersOnChart(ids[k]);
    std::vector<cv::Point2f> from, to;
    for (int c = 0; c < 4; ++c) {
      from.emplace_back(float(on_chart[std::size_t(c)].x()), float(on_chart[std::size_t(c)].y()));
      to.push_back(marker_corners[k][std::size_t(c)]);
    }
    const cv::Mat h = cv::getPerspectiveTransform(from, to);  // CV_64F
    for (int a = 0; a < 2; ++a) {
      for (int b = 0; b < 2; ++b) {
        const int corner_row = row + a, corner_column = column + b;  // column may equal `columns`: it wraps
        if (!chart.IsCorner(corner_row, corner_column)) continue;
        const double s0 = corner_column * chart.square_s_mm, t0 = corner_row * chart.square_t_mm;
        const ChartToImage map = [&h, s0, t0](double ds, double dt) {
          const double s = s0 + ds, t = t0 + dt;
          const double x = h.at<double>(0, 0) * s + h.at<double>(0, 1) * t + h.at<double>(0, 2);
          const double y = h.at<double>(1, 0) * s + h.at<double>(1, 1) * t + h.at<double>(1, 2);
          const double w = h.at<double>(2, 0) * s + h.at<double>(2, 1) * t + h.at<double>(2, 2);
          return Eigen::Vector2d(x / w, y / w);
        };
        Eigen::Vector2d pixel;
        const Refined r = RefineCorner(grey, chart, corner_row, corner_column, map, options, &pixel);
        if (r == Refined::kOk) {
          candidates[chart.CornerId(corner_row, corner_column)].push_back(pixel);
        } else if (r == Refined::kBadPattern) {
          ++out.rejected_pattern;
        }
      }
    }
  }
  for (const auto& [id, positions] : candidates) {
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const Eigen::Vector2d& p : positions) mean += p;
    mean /= double(positions.size());
    bool agree = true;
    for (const Eigen::Vector2d& p : positions) agree = agree && (p - mean).norm() <= 0.5 * options.max_disagreement_px;
    if (!agree) {
      ++out.rejected_disagreement;
      continue;
    }
    out.corners.push_back({id, mean, int(positions.size())});
  }
  return out;
}

CornerDetection DetectCornersFromPose(const RangeImage& image, const CylinderTarget& target,
                                      const Rigid3d& target_from_camera, const CornerDetectionOptions& options) {
  CheckInputs(image, options);
  std::string why;
  if (!target.Check(&why)) throw InputError("target: " + why);
  const cv::Mat grey = GreyTexture(image);
  const ChartSpec chart = target.chart();
  const Rigid3d camera_from_target = target_from_camera.Inverse();
  const Eigen::Vector3d centre = target_from_camera.translation;
  const double cos_max = std::cos(options.max_view_angle_deg * M_PI / 180);
  const double r = target.radius_mm();
  CornerDetection out;
  for (int row = 1; row < target.rows; ++row) {
    for (int column = 0; column < target.columns; ++column) {
      const int id = target.CornerId(row, column);
      const Eigen::Vector3d x = target.CornerPoint(id);
      if (target.NormalAt(x).dot((centre - x).normalized()) < cos_max) continue;
      const Eigen::Vector3d in_camera = camera_from_target * x;
      if (in_camera.z() <= 0) continue;
      const Eigen::Vector2d predicted = image.camera.Project(in_camera);
      if (!image.camera.Contains(predicted)) continue;
      const double s0 = column * target.square_s_mm(), t0 = row * target.square_t_mm();
      const ChartToImage map = [&, s0, t0](double ds, double dt) {
        const double angle = (s0 + ds) / r;
        const Eigen::Vector3d p(r * std::cos(angle), r * std::sin(angle), t0 + dt);
        return image.camera.Project(camera_from_target * p);
      };
      Eigen::Vector2d pixel;
      const Refined result = RefineCorner(grey, chart, row, column, map, options, &pixel);
      if (result == Refined::kOk) {
        out.corners.push_back({id, pixel, 0});
      } else if (result == Refined::kBadPattern) {
        ++out.rejected_pattern;
      }
    }
  }
  std::sort(out.corners.begin(), out.corners.end(),
            [](const CornerObservation& a, const CornerObservation& b) { return a.id < b.id; });
  return out;
}

}  // namespace polescan
