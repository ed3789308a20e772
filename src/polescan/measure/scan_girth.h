// Girths as a tape takes them on a scanned body: around the scanned surface
// where the scan has data, and over the fitted body only where it has a hole.
//
//   const Girth on_fit = MeasureBody(fit_mesh, landmarks).girths.at("waist_girth");
//   const ScanGirth tape = GirthOnScan(on_fit, scan);
//   tape.girth_mm        // convex hull of scan points in the plane, fit points in the holes
//   tape.scan_fraction   // share of the tape's length that runs over scan points
//
// Each point of the fitted body's section there (its kept part: the same
// contours and cuts as on the fit) is replaced by the mean of the scan points
// within band_mm of the plane and radius_mm of it, when there are at least
// min_points of them: the scanned surface at that point with its noise
// averaged (a hull of the raw points would take the outermost noise, about
// +3 to +5 mm on a 350 mm girth at the paper's rig's noise). A section point
// without them marks a hole, and stays as the fit has it.
#pragma once

#include "polescan/measure/slice.h"
#include "polescan/mesh/point_cloud.h"

namespace polescan {

struct ScanGirthOptions {
  double band_mm = 1.5;
  double radius_mm = 4;
  int min_points = 3;
};

struct ScanGirth {
  double girth_mm = 0;
  double scan_fraction = 0;   // of the hull's length, between two scan points
  int scan_points = 0;        // section points the scan gave
  int fit_points = 0;         // section points the fit gave (holes)
};

ScanGirth GirthOnScan(const Girth& on_fit, const PointCloud& scan, const ScanGirthOptions& options = {});

}  // namespace polescan
