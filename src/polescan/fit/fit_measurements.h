// Body measurements of a fitted scan, as polescan-measure takes them
// (docs/measurements.md):
//
//   Landmarks l = fit_landmarks;                 // fit.json's
//   if (sex == Sex::kFemale) AddWomansLandmarks(fit_mesh, &l);
//   const std::vector<ScanMeasurement> m = MeasureFittedScan(fit_mesh, l, scan, sex);
//
// Every definition is taken on the fitted body (its planes, contours and
// landmarks). A girth is then taken again as a tape takes it on the scan
// (TapeOnScan): around the scanned surface where the scan has data, over the
// fit only where it has a hole. Stature is the scan's highest point when the
// scan reaches as high as the fit. The other measurements are the fit's.
#pragma once

#include <string>
#include <vector>

#include "polescan/measure/body_measurements.h"
#include "polescan/measure/sex.h"
#include "polescan/measure/slice.h"
#include "polescan/mesh/point_cloud.h"
#include "polescan/mesh/triangle_mesh.h"

namespace polescan {

struct ScanMeasurement {
  std::string key;
  double value_mm = 0;
  std::string source;        // "scan", "fit" or "scan+fit"
  double scan_fraction = 0;  // girths: share of the tape's length between scan points; stature: 1 from the scan
  double fit_mm = 0;         // the same definition on the fitted body alone
};

// The girth `on_fit` (a section of the fitted body) as a tape takes it on
// the scan. Each point of the section's kept part is replaced by the mean of
// the scan points within 1.5 mm of the plane and 4 mm of it, when there are
// at least 3: the scanned surface there with its noise averaged (a hull of
// the raw points would take the outermost noise, +3 to +5 mm on a 350 mm
// girth at the paper's rig's noise). A section point without them marks a
// hole and stays as the fit has it. source: "scan" when no point stayed,
// "scan+fit" when some did, "fit" (the fit's girth) when the scan gave none.
ScanMeasurement TapeOnScan(const std::string& key, const Girth& on_fit, const PointCloud& scan);

// A woman's landmarks that polescan-measure takes from the fit's own: the
// inframammary folds (the under-bust level) as the front-most points of the
// fit's under_bust curve at least 40 mm either side of the midline, and the
// chest points (the bust girth passes over them) as the fit's bust points.
// InputError when the fit has no curves or its under_bust curve no front
// points on both sides.
void AddWomansLandmarks(const TriangleMesh& fit, Landmarks* landmarks);

// BodyMeasurementKeys(sex) of the fit, girths and stature taken on the scan.
std::vector<ScanMeasurement> MeasureFittedScan(const TriangleMesh& fit, const Landmarks& landmarks,
                                               const PointCloud& scan, Sex sex);

}  // namespace polescan
