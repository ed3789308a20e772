// Fitting the body template (body_template.h) to a scan, automatically:
//
//   const BodyTemplate t = ReadBodyTemplate("datasets/templates/body_template.ply");
//   const FitResult fit = FitTemplate(t, ReadCloudPly("work/S1/cloud.ply"), {}, "work/S1/cloud.ply");
//   WritePly("fit.ply", fit.mesh);   // label: region, curves: curve bits, support: 1 where data held it
//
// 1. Frame (scan_frame.h): floor, stature, facing and trunk centre found on
//    the cloud; the template is turned, moved and scaled onto them. A crown
//    the scan misses makes the cloud's top too low, so short shape
//    fits estimate the stature, and the template is placed again at each.
// 2. Shape space: one affine map per region (15 x 12 parameters: length,
//    girth, pose), blended smoothly across the region boundaries, fitted to
//    closest points both ways (template to scan and scan to template, with
//    compatible normals) in shrinking search radii; neighbouring regions'
//    maps agree where the regions meet and are alike in scale and turn, so
//    a region the scan sees in part (a head without its crown) follows its
//    neighbours.
// 3. Non-rigid, coarse to fine: every vertex free, pulled to the tangent
//    plane of its closest scan point where the scan has data, held by a
//    stiffness term that keeps each vertex's offset from its neighbours (the
//    discrete Laplacian) as in the shape-space fit: a membrane of springs
//    between neighbours, the paper's mass-spring model in its linear form.
//    The stiffness falls over the rounds; each round is one sparse linear
//    solve (Eigen's LDLT), so the result is deterministic. Where the scan
//    has a hole no data term acts, and the surface there follows the
//    shape-space fit smoothly.
#pragma once

#include <string>
#include <vector>

#include "polescan/fit/body_template.h"
#include "polescan/fit/scan_frame.h"
#include "polescan/measure/body_measurements.h"
#include "polescan/mesh/point_cloud.h"
#include "polescan/mesh/triangle_mesh.h"

namespace polescan {

struct FitOptions {
  int scan_samples = 200000;            // scan points used (an even subset when there are more)
  int stature_passes = 2;               // short shape fits that estimate the stature (0: place at the cloud's top)
  int stature_iterations = 6;           // rounds of each
  int shape_iterations = 12;            // rounds of the shape-space fit
  double shape_start_mm = 120;          // its first closest-point search radius, shrinking to shape_end_mm
  double shape_end_mm = 25;
  double shape_smoothness = 0.5;        // weight of neighbouring regions' agreement (per boundary vertex)
  double shape_alike = 0.05;            // weight of neighbouring regions' maps being alike (scale, turn)
  std::vector<double> stiffness = {20, 6, 2, 0.7, 0.25};  // non-rigid rounds: stiffness of each
  int rounds_per_stiffness = 2;         // closest points found again this many times per stiffness
  double max_distance_mm = 15;          // non-rigid: a closest point farther than this is no data
  double max_normal_angle_deg = 60;     // closest points with normals further apart are no data
  double support_mm = 4;                // a vertex is supported when its closest scan point is this near
  double rim_mm = 10;                   // neighbourhood radius that finds the rim of the data (never a target)
  void Check() const;                   // InputError naming the field
};

struct RegionResidual {
  std::string region;
  int vertices = 0, supported = 0;
  double rms_mm = 0;  // supported vertices' distances to their scan points
};

struct FitResult {
  TriangleMesh mesh;                    // the fitted template: labels, curves, support
  Landmarks landmarks;                  // the template's landmarks where the fit put them
  ScanFrame frame;
  double stature_estimate_mm = 0;       // the stature the template was placed at (>= frame.stature_mm)
  std::vector<RegionResidual> regions;  // by BodyPart id
  double shape_seconds = 0, nonrigid_seconds = 0;
};

FitResult FitTemplate(const BodyTemplate& body_template, const PointCloud& scan, const FitOptions& options,
                      const std::string& what);

}  // namespace polescan
