// The ChArUco-style chart printed on polescan's calibration targets (the
// cylinder, the planar board), in chart coordinates: s along its columns,
// t along its rows, mm, origin at the corner of square (0, 0).
//
// Square (row i, column j) is black when i + j is even; white square (i, j)
// holds ArUco marker (i * columns + j) / 2 (DICT_4X4_1000), centred, its
// bitmap upright (cell row 0 towards larger t, cell column 0 towards smaller
// s). The calibration points are the inner corners: corner (i, j) at
// (j * square_s_mm, i * square_t_mm) has id i * columns + j. A chart that
// wraps (around a cylinder) has no first and last column: every column's
// corners are inner ones and column `columns` is column 0.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace polescan {

struct ChartSpec {
  int columns = 0, rows = 0;     // squares
  double square_s_mm = 0, square_t_mm = 0;
  double marker_fraction = 0.7;  // marker side / the smaller side of a square
  bool wraps = false;

  double marker_side_mm() const;
  // White margin between a square's edge and its marker.
  double margin_mm() const;
  int num_markers() const { return rows * columns / 2; }
  // Marker m sits in white square (row, column); false when no white square has id m.
  bool SquareOfMarker(int marker_id, int* row, int* column) const;
  // The four corners of marker m in ArUco's order (top-left, top-right,
  // bottom-right, bottom-left of its bitmap), chart coordinates.
  std::vector<Eigen::Vector2d> MarkerCornersOnChart(int marker_id) const;
  // Whether (row, column) is an inner corner, and its id (column modulo columns when the chart wraps).
  bool IsCorner(int row, int column) const;
  int CornerId(int row, int column) const;
  int CornerRow(int id) const { return id / columns; }
  int CornerColumn(int id) const { return id % columns; }
};

}  // namespace polescan
