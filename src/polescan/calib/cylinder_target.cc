#include "polescan/calib/cylinder_target.h"

#include <cmath>

#include "polescan/util/error.h"
#include "polescan/util/json.h"

namespace polescan {

double CylinderTarget::square_s_mm() const { return 2 * M_PI * radius_mm() / columns; }

ChartSpec CylinderTarget::chart() const {
  ChartSpec c;
  c.columns = columns;
  c.rows = rows;
  c.square_s_mm = square_s_mm();
  c.square_t_mm = square_t_mm();
  c.marker_fraction = marker_fraction;
  c.wraps = true;
  return c;
}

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

void CheckTargetFormat(const JsonField& root, const char* kind) {
  if (root["format_name"].String() != "polescan-target") root["format_name"].Fail("expected \"polescan-target\"");
  const std::string version = root["format_version"].String();
  if (version.rfind("1.", 0) != 0) root["format_version"].Fail("major version " + version + " is not 1");
  if (root["kind"].String() != kind) root["kind"].Fail(std::string("expected \"") + kind + "\"");
}

CylinderTarget LoadCylinderTarget(const std::string& path) {
  const JsonDocument doc = JsonDocument::Load(path);
  const JsonField root = doc.root();
  root.RejectUnknownKeys({"format_name", "format_version", "target_id", "description", "kind", "diameter_mm",
                          "height_mm", "chart"});
  CheckTargetFormat(root, "cylinder");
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
