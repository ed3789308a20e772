// The rig's extrinsics from one decoded capture of the cylinder target
// (format/calibration.md):
//
// 1. Per rangefinder: the chart's corners in its texture (target_corners.h),
//    their 3D positions in its camera frame from its range image
//    (surface_point.h), and the paper's equation 1: the least-squares
//    Euclidean transform onto the corners' known positions on the cylinder
//    (rigid_fit.h, with RANSAC against misidentified corners). With that pose
//    every corner facing the camera is looked for again and the fit repeated.
// 2. One Ceres problem over all rangefinders' poses, started from step 1,
//    with a Huber loss: the reprojection of every corner (reprojection_cost.h),
//    its 3D measurement (target_point_cost.h), the disagreement of corners
//    measured by two rangefinders (shared_point_cost.h) and the distance of
//    range points to the cylinder surface (cylinder_surface_cost.h);
//    observations left beyond max_residual_sigmas are dropped and the
//    problem solved again.
// 3. The paper's Table 1 (equation 2: the 3D disagreement of corners measured
//    by two rangefinders) for the poses of step 1 and of step 2.
//
// The world frame is the target's (cylinder_target.h). Intrinsics and
// camera_from_projector are the range bundle's, not refined here.
//
//   const RangeBundle range = ReadRangeBundle("work/cylinder/range.h5");
//   const RigCalibration c = CalibrateRig(range, "work/cylinder/range.h5", target, {});
//   WriteFileAtomically("calibration/S1.json", CalibrationJson(c, ...).dump(2));
#pragma once

#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "polescan/bundle/range_bundle.h"
#include "polescan/calib/cylinder_target.h"
#include "polescan/calib/rigid_fit.h"
#include "polescan/calib/surface_point.h"
#include "polescan/calib/target_corners.h"
#include "polescan/geometry/rigid3.h"
#include "polescan/rig/calibration.h"  // DisagreementTable, SolverReport, PoseError

namespace polescan {

struct RigCalibrationOptions {
  CornerDetectionOptions corners;
  SurfacePointOptions surface;
  RobustFitOptions fit;
  int min_corners = 12;  // per rangefinder, measured in 3D and consistent; fewer is an error naming it
  // Standard deviations that weight the bundle adjustment's terms.
  double sigma_px = 0.15;          // corner position in the image
  double sigma_point_mm = 0.5;     // corner measured by the range image
  double sigma_shared_mm = 0.7;    // difference of two such measurements
  double sigma_surface_mm = 0.5;   // one range pixel on the cylinder
  int surface_stride_px = 8;       // range points used for the surface term: every 8th pixel each way
  double surface_band_mm = 5;      // ... within this of the cylinder at the least-squares pose
  double huber_sigmas = 3;         // Huber loss scale, in standard deviations
  double max_residual_sigmas = 5;  // drop observations beyond this after a solve, then solve again
  int max_solves = 3;
  bool bundle_adjust = true;       // false: report the least-squares poses only
  bool Check(std::string* why) const;
};

struct CornerMeasurement {
  CornerObservation corner;
  bool measured = false;         // has a 3D point from the range image
  Eigen::Vector3d in_camera = Eigen::Vector3d::Zero();
  double fit_rms_mm = 0;         // of the range fit at the corner
  bool inlier = false;           // consistent with equation 1's transform
  bool used = false;             // 3D term kept by the bundle adjustment (not dropped as an outlier)
  bool reprojected = false;      // image term kept by the bundle adjustment
};

struct RangefinderCalibration {
  std::string id;
  Rigid3d nominal_world_from_camera;   // the rig description's (the bundle's)
  Rigid3d least_squares_world_from_camera;  // equation 1
  Rigid3d world_from_camera;           // after bundle adjustment (= least squares when not adjusted)
  int markers_found = 0, markers_rejected = 0;
  int corners_from_markers = 0;        // step 1
  int corners_detected = 0;            // step 2 (by the pose)
  int corners_rejected_pattern = 0, corners_rejected_disagreement = 0;
  int corners_rejected_identity = 0;   // step 1: measured but inconsistent with equation 1 (a wrong marker id, an occluder)
  int corners_measured = 0, corners_inlier = 0, corners_used = 0;
  int surface_points = 0;
  double least_squares_rms_mm = 0;     // equation 1 residual over its inliers
  // After the final solve, over the observations kept:
  double reprojection_rms_px = 0;
  double point_rms_mm = 0;             // 3D corner residual
  double surface_rms_mm = 0;           // distance of range points to the cylinder
  std::vector<CornerMeasurement> corners;
};

struct RigCalibration {
  std::string rig_id, session_id, source_range, source_range_sha256;
  CylinderTarget target;
  std::vector<RangefinderCalibration> rangefinders;  // in the range bundle's order
  DisagreementTable least_squares_table, bundle_adjusted_table;
  SolverReport solver;
  double detect_s = 0, least_squares_s = 0, bundle_adjust_s = 0;
};

// InputError "<range_name>: ..." when the bundle is not of a calibration
// target, or a rangefinder sees too few corners (naming it).
RigCalibration CalibrateRig(const RangeBundle& range, const std::string& range_name, const CylinderTarget& target,
                            const RigCalibrationOptions& options);

// Table 1 for given poses (world_from_camera per rangefinder, in the calibration's order).
DisagreementTable Disagreement(const RigCalibration& c, const std::vector<Rigid3d>& world_from_camera);

std::vector<PoseError> PoseErrors(const RigCalibration& c, const std::map<std::string, Rigid3d>& true_world_from_camera);

}  // namespace polescan
