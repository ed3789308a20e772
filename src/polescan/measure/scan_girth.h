// Girths as a tape takes them on a scanned body: around the scanned surface
// where the scan has data, and over the fitted body only where it has a hole.
//
//   const Girth on_fit = MeasureBody(fit_mesh, landmarks).girths.at("waist_girth");
//   const ScanGirth tape = GirthOnScan(on_fit, scan);
//   tape.girth_mm        // convex hull of scan points in the plane, fit points in the holes
//   tape.scan_fraction   // share of the tape's length that runs over scan points
//
// The scan points taken are those within band_mm of the measuring plane and
// within reach_mm (in the plane) of the fitted body's section there (its
// kept part: the same contours and cuts as on the fit); a point of the fit's
// section with no such scan point within gap_mm marks a hole, and stays.
#pragma once

#include "polescan/measure/slice.h"
#include "polescan/mesh/point_cloud.h"

namespace polescan {

struct ScanGirthOptions {
  double band_mm = 1.5;
  double reach_mm = 12;
  double gap_mm = 6;
};

struct ScanGirth {
  double girth_mm = 0;
  double scan_fraction = 0;   // of the hull's length, between two scan points
  int scan_points = 0;        // scan points taken
  int fit_points = 0;         // fit section points kept for holes
};

ScanGirth GirthOnScan(const Girth& on_fit, const PointCloud& scan, const ScanGirthOptions& options = {});

}  // namespace polescan
