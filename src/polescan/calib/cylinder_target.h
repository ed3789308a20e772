// The calibration target of the rig (format/calibration.md, "Target"): the
// paper's cylinder carrying a ChArUco-style chart. Its frame is the world
// frame of every calibration made with it: +Z up the cylinder's axis from the
// floor, +X through the chart's column 0.
//
// Chart conventions (the simulator prints the same chart): square (row i from
// the bottom, column j counter-clockwise seen from above, starting at +X) is
// black when i + j is even; the white square (i, j) holds ArUco marker
// (i * columns + j) / 2, its cell row 0 at the top, cell column 0 towards
// smaller j. The calibration points are the chart's inner corners: corner
// (i, j), 1 <= i < rows, has id i * columns + j and lies at angle
// 2 pi j / columns, height i * square_t_mm.
//
//   const CylinderTarget target = LoadCylinderTarget("datasets/targets/yamauchi2007-cylinder.json");
//   Eigen::Vector3d p = target.CornerPoint(target.CornerId(3, 5));
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "polescan/calib/chart.h"

namespace polescan {

struct CylinderTarget {
  std::string target_id;
  double diameter_mm = 415;
  double height_mm = 1800;
  std::string dictionary = "DICT_4X4_1000";
  int columns = 26;  // squares around
  int rows = 36;     // squares up
  double marker_fraction = 0.7;  // marker side / the smaller side of a square

  double radius_mm() const { return 0.5 * diameter_mm; }
  double square_s_mm() const;  // arc length of a square around
  double square_t_mm() const { return height_mm / rows; }
  bool Check(std::string* why) const;
  // The chart wrapped around it (wraps: column `columns` is column 0).
  ChartSpec chart() const;

  int num_corners() const { return rows * columns; }  // ids 0 .. rows * columns - 1; rows 1 .. rows - 1 are points
  int CornerId(int row, int column) const { return chart().CornerId(row, column); }  // column taken modulo columns
  bool IsCorner(int id) const { return id >= columns && id < rows * columns; }
  int CornerRow(int id) const { return id / columns; }
  int CornerColumn(int id) const { return id % columns; }
  // A corner's position in the target (world) frame, mm, and the outward normal there.
  Eigen::Vector3d CornerPoint(int id) const;
  Eigen::Vector3d NormalAt(const Eigen::Vector3d& point) const;
  // Chart coordinates (s along the arc from column 0, t up) of a target-frame point.
  Eigen::Vector2d ChartCoordinates(const Eigen::Vector3d& point) const;
  int num_markers() const { return rows * columns / 2; }
};

class JsonField;
// The header every target description shares: format_name "polescan-target",
// major version 1, and `kind` equal to the one expected.
void CheckTargetFormat(const JsonField& root, const char* kind);

// Reads a target description (format_name "polescan-target"); InputError
// naming the file and field on anything malformed.
CylinderTarget LoadCylinderTarget(const std::string& path);

}  // namespace polescan
