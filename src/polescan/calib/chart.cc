#include "polescan/calib/chart.h"

#include <algorithm>

namespace polescan {

double ChartSpec::marker_side_mm() const { return marker_fraction * std::min(square_s_mm, square_t_mm); }

double ChartSpec::margin_mm() const { return 0.5 * (std::min(square_s_mm, square_t_mm) - marker_side_mm()); }

bool ChartSpec::SquareOfMarker(int marker_id, int* row, int* column) const {
  if (marker_id < 0 || marker_id >= num_markers()) return false;
  // White squares in row-major order: (i, j) is white when i + j is odd and
  // has id (i * columns + j) / 2; with an odd column count a row's first
  // white square alternates, which the parity step below handles too.
  const int index = 2 * marker_id;
  int i = index / columns;
  int j = index % columns;
  if ((i + j) % 2 == 0) ++j;
  if (j >= columns) {
    ++i;
    j -= columns;
  }
  if (i >= rows || (i * columns + j) / 2 != marker_id) return false;
  *row = i;
  *column = j;
  return true;
}

std::vector<Eigen::Vector2d> ChartSpec::MarkerCornersOnChart(int marker_id) const {
  int i = 0, j = 0;
  if (!SquareOfMarker(marker_id, &i, &j)) return {};
  const double sc = (j + 0.5) * square_s_mm, tc = (i + 0.5) * square_t_mm, h = 0.5 * marker_side_mm();
  return {Eigen::Vector2d(sc - h, tc + h), Eigen::Vector2d(sc + h, tc + h), Eigen::Vector2d(sc + h, tc - h),
          Eigen::Vector2d(sc - h, tc - h)};
}

bool ChartSpec::IsCorner(int row, int column) const {
  if (row <= 0 || row >= rows) return false;
  return wraps || (column > 0 && column < columns);
}

int ChartSpec::CornerId(int row, int column) const {
  const int j = wraps ? ((column % columns) + columns) % columns : column;
  return row * columns + j;
}

}  // namespace polescan
