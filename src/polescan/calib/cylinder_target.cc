#include "polescan/calib/cylinder_target.h"

#include <cmath>

#include "polescan/util/error.h"
#include "polescan/util/json.h"

namespace polescan {

double CylinderTarget::square_s_mm() const { return 2 * M_PI * radius_mm() / columns; }

double CylinderTarget::marker_side_mm() const { return marker_fraction * std::min(square_s_mm(), square_t_mm()); }

bool CylinderTarget::Check(std::string* why) const {
  if (!(diameter_mm > 0) || !(height_mm > 0)) {
    *why = "diameter_mm and height_mm must be positive";
    return false;
  }
  if (columns < 4 || columns % 2 != 0 || rows < 2) {
    *why = "chart.columns must be even and at least 4, chart.rows at least 2";
    return false;
  }
  if (!(marker_fraction > 0.2 && marker_fraction < 0.95)) {
    *why = "chart.marker_fraction must lie in (0.2, 0.95)";
    return false;
  }
  if (dictionary != "DICT_4X4_1000") {
    *why = "chart.dictionary: only DICT_4X4_1000 is supported";
    return false;
  }
  if (num_markers() > 1000) {
    *why = "the chart needs more than the dictionary's 1000 markers";
    return false;
  }
  return true;
}

int CylinderTarget::CornerId(int row, int column) const {
  const int j = ((column % columns) + columns) % columns;
  return row * columns + j;
}

Eigen::Vector3d CylinderTarget::CornerPoint(int id) const {
  const double angle = 2 * M_PI * CornerColumn(id) / columns;
  return Eigen::Vector3d(radius_mm() * std::cos(angle), radius_mm() * std::sin(angle), CornerRow(id) * square_t_mm());
}

Eigen::Vector3d CylinderTarget::NormalAt(const Eigen::Vector3d& point) const {
  const Eigen::Vector2d xy = point.head<2>();
  const double n = xy.norm();
  if (n == 0) return Eigen::Vector3d::UnitX();
  return Eigen::Vector3d(xy.x() / n, xy.y() / n, 0);
}

Eigen::Vector2d CylinderTarget::ChartCoordinates(const Eigen::Vector3d& point) const {
  double angle = std::atan2(point.y(), point.x());
  if (angle < 0) angle += 2 * M_PI;
  return Eigen::Vector2d(radius_mm() * angle, point.z());
}

bool CylinderTarget::SquareOfMarker(int marker_id, int* row, int* column) const {
  if (marker_id < 0 || marker_id >= num_markers()) return false;
  // White squares in row-major order: square (i, j) is white when i + j is
  // odd, and its id is (i * columns + j) / 2 (columns is even).
  const int index = 2 * marker_id;
  const int i = index / columns;
  int j = index % columns;
  if ((i + j) % 2 == 0) ++j;
  *row = i;
  *column = j;
  return true;
}

std::vector<Eigen::Vector2d> CylinderTarget::MarkerCornersOnChart(int marker_id) const {
  int i = 0, j = 0;
  if (!SquareOfMarker(marker_id, &i, &j)) return {};
  const double sc = (j + 0.5) * square_s_mm(), tc = (i + 0.5) * square_t_mm(), h = 0.5 * marker_side_mm();
  return {Eigen::Vector2d(sc - h, tc + h), Eigen::Vector2d(sc + h, tc + h), Eigen::Vector2d(sc + h, tc - h),
          Eigen::Vector2d(sc - h, tc - h)};
}

CylinderTarget LoadCylinderTarget(const std::string& path) {
  const JsonDocument doc = JsonDocument::Load(path);
  const JsonField root = doc.root();
  root.RejectUnknownKeys({"format_name", "format_version", "target_id", "description", "kind", "diameter_mm",
                          "height_mm", "chart"});
  if (root["format_name"].String() != "polescan-target") root["format_name"].Fail("expected \"polescan-target\"");
  const std::string version = root["format_version"].String();
  if (version.rfind("1.", 0) != 0) root["format_version"].Fail("major version " + version + " is not 1");
  root["kind"].OneOf({"cylinder"});
  CylinderTarget t;
  t.target_id = root["target_id"].String();
  t.diameter_mm = root["diameter_mm"].NumberIn(1, 1e5);
  t.height_mm = root["height_mm"].NumberIn(1, 1e5);
  const JsonField chart = root["chart"];
  chart.RejectUnknownKeys({"dictionary", "columns", "rows", "marker_fraction"});
  t.dictionary = chart["dictionary"].OneOf({"DICT_4X4_1000"});
  t.columns = int(chart["columns"].IntegerIn(4, 1000));
  t.rows = int(chart["rows"].IntegerIn(2, 1000));
  t.marker_fraction = chart["marker_fraction"].NumberIn(0.2, 0.95);
  std::string why;
  if (!t.Check(&why)) throw InputError(path + ": " + why);
  return t;
}

}  // namespace polescan
