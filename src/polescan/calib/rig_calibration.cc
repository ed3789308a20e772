#include "polescan/calib/rig_calibration.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include <ceres/ceres.h>
#include <fmt/format.h>

#include "polescan/calib/internal/cylinder_surface_cost.h"
#include "polescan/calib/internal/pose_parameters.h"
#include "polescan/calib/internal/reprojection_cost.h"
#include "polescan/calib/internal/shared_point_cost.h"
#include "polescan/calib/internal/target_point_cost.h"
#include "polescan/util/error.h"
#include "polescan/util/timer.h"

namespace polescan {

bool RigCalibrationOptions::Check(std::string* why) const {
  if (!corners.Check(why) || !surface.Check(why)) return false;
  if (min_corners < 4) {
    *why = "min_corners must be at least 4";
    return false;
  }
  if (!(sigma_px > 0 && sigma_point_mm > 0 && sigma_shared_mm > 0 && sigma_surface_mm > 0)) {
    *why = "standard deviations must be positive";
    return false;
  }
  if (surface_stride_px < 1 || !(surface_band_mm > 0) || !(huber_sigmas > 0) || !(max_residual_sigmas > 0) ||
      max_solves < 1) {
    *why = "surface_stride_px >= 1, surface_band_mm, huber_sigmas and max_residual_sigmas > 0, max_solves >= 1";
    return false;
  }
  return true;
}

namespace {

double RadialError(const CylinderTarget& target, const Eigen::Vector3d& world) {
  return world.head<2>().norm() - target.radius_mm();
}

// 3D points of detected corners, then equation 1 with RANSAC.
RobustFit MeasureAndFit(const RangeImage& image, const CylinderTarget& target, const RigCalibrationOptions& o,
                        const std::vector<CornerObservation>& corners, std::vector<CornerMeasurement>* out) {
  out->clear();
  std::vector<Eigen::Vector3d> p, q;
  std::vector<std::size_t> index;
  for (const CornerObservation& c : corners) {
    CornerMeasurement m;
    m.corner = c;
    SurfacePoint s;
    if (SurfacePointAt(image, c.pixel, o.surface, &s)) {
      m.measured = true;
      m.in_camera = s.point;
      m.fit_rms_mm = s.rms_mm;
      p.push_back(s.point);
      q.push_back(target.CornerPoint(c.id));
      index.push_back(out->size());
    }
    out->push_back(m);
  }
  RobustFit fit = RobustFitRigid(p, q, o.fit);
  if (fit.ok) {
    for (std::size_t k = 0; k < index.size(); ++k) (*out)[index[k]].inlier = fit.inlier[k];
  }
  return fit;
}

int Count(const std::vector<CornerMeasurement>& c, bool CornerMeasurement::*field) {
  int n = 0;
  for (const CornerMeasurement& m : c) n += m.*field;
  return n;
}

// Count, mean, sample standard deviation and maximum of disagreements.
DisagreementRow RowOf(const std::vector<double>& d) {
  DisagreementRow row;
  row.points = int(d.size());
  if (d.empty()) return row;
  double sum = 0, sum2 = 0;
  for (double x : d) {
    sum += x;
    sum2 += x * x;
    row.max_mm = std::max(row.max_mm, x);
  }
  const double n = double(d.size());
  row.mean_mm = sum / n;
  row.sd_mm = d.size() > 1 ? std::sqrt(std::max(0.0, (sum2 - sum * sum / n) / (n - 1))) : 0;
  return row;
}

}  // namespace

DisagreementTable Disagreement(const RigCalibration& c, const std::vector<Rigid3d>& world_from_camera) {
  DisagreementTable table;
  std::vector<double> all;
  for (std::size_t a = 0; a < c.rangefinders.size(); ++a) {
    for (std::size_t b = a + 1; b < c.rangefinders.size(); ++b) {
      std::vector<double> d;
      for (const CornerMeasurement& ma : c.rangefinders[a].corners) {
        if (!ma.used) continue;
        for (const CornerMeasurement& mb : c.rangefinders[b].corners) {
          if (!mb.used || mb.corner.id != ma.corner.id) continue;
          d.push_back((world_from_camera[a] * ma.in_camera - world_from_camera[b] * mb.in_camera).norm());
        }
      }
      if (d.empty()) continue;
      DisagreementRow row = RowOf(d);
      row.a = c.rangefinders[a].id;
      row.b = c.rangefinders[b].id;
      table.pairs.push_back(row);
      all.insert(all.end(), d.begin(), d.end());
    }
  }
  table.total = RowOf(all);
  return table;
}

namespace {

// Step 1 for one rangefinder: the target's corners detected (from the markers,
// then again from the pose they give), measured in the range image, and
// equation 1 fitted to them; and the range points on the cylinder for the
// adjustment's surface term.
void FitRangefinder(const RangeImage& image, const std::string& range_name, const CylinderTarget& target,
                    const RigCalibrationOptions& o, RangefinderCalibration* out, std::vector<Eigen::Vector3d>* surface) {
  RangefinderCalibration& r = *out;
  r.id = image.id;
  r.nominal_world_from_camera = image.nominal_world_from_camera;
  const CornerDetection from_markers = DetectCornersFromMarkers(image, target.chart(), o.corners);
  r.markers_found = from_markers.markers_found;
  r.markers_rejected = from_markers.markers_rejected;
  r.corners_from_markers = int(from_markers.corners.size());
  r.corners_rejected_disagreement = from_markers.rejected_disagreement;
  RobustFit fit = MeasureAndFit(image, target, o, from_markers.corners, &r.corners);
  r.corners_rejected_identity = Count(r.corners, &CornerMeasurement::measured) - Count(r.corners, &CornerMeasurement::inlier);
  const auto too_few = [&](int found, const char* what) {
    throw InputError(fmt::format("{}: rangefinder {}: {} target corners {} ({} markers found), at least {} needed",
                                 range_name, image.id, found, what, r.markers_found, o.min_corners));
  };
  // A pose needs a few consistent corners; the count that matters is the final one.
  if (!fit.ok || fit.inliers < std::min(o.min_corners, 6)) too_few(fit.ok ? fit.inliers : 0, "measured consistently");
  // Again with every corner the pose predicts.
  const CornerDetection from_pose = DetectCornersFromPose(image, target, fit.q_from_p, o.corners);
  r.corners_detected = int(from_pose.corners.size());
  r.corners_rejected_pattern = from_pose.rejected_pattern;
  std::vector<CornerMeasurement> again;
  const RobustFit fit2 = MeasureAndFit(image, target, o, from_pose.corners, &again);
  if (fit2.ok && fit2.inliers >= fit.inliers) {
    fit = fit2;
    r.corners = std::move(again);
  }
  r.corners_measured = Count(r.corners, &CornerMeasurement::measured);
  r.corners_inlier = Count(r.corners, &CornerMeasurement::inlier);
  if (r.corners_inlier < o.min_corners) too_few(r.corners_inlier, "measured consistently");
  r.least_squares_world_from_camera = fit.q_from_p;
  r.world_from_camera = fit.q_from_p;
  r.least_squares_rms_mm = fit.rms_mm;
  for (CornerMeasurement& m : r.corners) m.used = m.inlier;
  // Range points on the cylinder, for the surface term.
  for (int y = o.surface_stride_px / 2; y < image.height; y += o.surface_stride_px) {
    for (int x = o.surface_stride_px / 2; x < image.width; x += o.surface_stride_px) {
      const std::size_t i = std::size_t(y) * std::size_t(image.width) + std::size_t(x);
      if (!image.IsSubStripe(i)) continue;  // the calibration measures with sub-stripe points only
      const Eigen::Vector3d p(image.xyz_mm[3 * i], image.xyz_mm[3 * i + 1], image.xyz_mm[3 * i + 2]);
      const Eigen::Vector3d w = fit.q_from_p * p;
      if (std::abs(RadialError(target, w)) > o.surface_band_mm || w.z() < 0 || w.z() > target.height_mm) continue;
      surface->push_back(p);
    }
  }
  r.surface_points = int(surface->size());
}

// One bundle adjustment over every pose: the corners' reprojections and
// points, the surface points still used, and the corners two rangefinders share.
ceres::Solver::Summary AdjustPoses(const RangeBundle& range, const CylinderTarget& target,
                                   const RigCalibrationOptions& o, const RigCalibration& c,
                                   const std::vector<std::vector<Eigen::Vector3d>>& surface,
                                   const std::vector<std::vector<bool>>& surface_used, std::vector<PoseBlock>* blocks) {
  const std::size_t n = c.rangefinders.size();
  std::vector<PoseBlock>& poses = *blocks;
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  ceres::HuberLoss loss(o.huber_sigmas);
  for (std::size_t k = 0; k < n; ++k) {
    problem.AddParameterBlock(poses[k].data(), 6);
    const RangeImage& image = range.rangefinders[k];
    const RangefinderCalibration& r = c.rangefinders[k];
    for (std::size_t j = 0; j < r.corners.size(); ++j) {
      const CornerMeasurement& m = r.corners[j];
      const Eigen::Vector3d x = target.CornerPoint(m.corner.id);
      if (m.reprojected) {
        problem.AddResidualBlock(TargetReprojectionCost::Create(image.camera, x, m.corner.pixel, o.sigma_px), &loss,
                                 poses[k].data());
      }
      if (m.used) {
        problem.AddResidualBlock(TargetPointCost::Create(m.in_camera, x, o.sigma_point_mm), &loss, poses[k].data());
      }
    }
    for (std::size_t j = 0; j < surface[k].size(); ++j) {
      if (!surface_used[k][j]) continue;
      problem.AddResidualBlock(CylinderSurfaceCost::Create(surface[k][j], target.radius_mm(), o.sigma_surface_mm),
                               &loss, poses[k].data());
    }
  }
  for (std::size_t a = 0; a < n; ++a) {
    for (std::size_t b = a + 1; b < n; ++b) {
      for (const CornerMeasurement& ma : c.rangefinders[a].corners) {
        if (!ma.used) continue;
        for (const CornerMeasurement& mb : c.rangefinders[b].corners) {
          if (!mb.used || mb.corner.id != ma.corner.id) continue;
          problem.AddResidualBlock(SharedPointCost::Create(ma.in_camera, mb.in_camera, o.sigma_shared_mm), &loss,
                                   poses[a].data(), poses[b].data());
        }
      }
    }
  }
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  solver_options.num_threads = 1;  // the same bytes on every machine
  solver_options.max_num_iterations = 100;
  solver_options.function_tolerance = 1e-12;
  solver_options.gradient_tolerance = 1e-12;
  solver_options.parameter_tolerance = 1e-12;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  return summary;
}

// Drops what the solution leaves beyond max_residual_sigmas; returns how many went.
int DropOutliers(const RangeBundle& range, const CylinderTarget& target, const RigCalibrationOptions& o,
                 const std::vector<PoseBlock>& poses, const std::vector<std::vector<Eigen::Vector3d>>& surface,
                 std::vector<std::vector<bool>>* used_surface, RigCalibration* calibration) {
  const std::size_t n = calibration->rangefinders.size();
  RigCalibration& c = *calibration;
  std::vector<std::vector<bool>>& surface_used = *used_surface;
  int dropped = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const Rigid3d pose = FromPoseBlock(poses[k]);
    const Rigid3d camera_from_world = pose.Inverse();
    RangefinderCalibration& r = c.rangefinders[k];
    const CameraModel& camera = range.rangefinders[k].camera;
    for (std::size_t j = 0; j < r.corners.size(); ++j) {
      CornerMeasurement& m = r.corners[j];
      const Eigen::Vector3d x = target.CornerPoint(m.corner.id);
      if (m.reprojected) {
        const Eigen::Vector3d in_camera = camera_from_world * x;
        if (in_camera.z() <= 0 ||
            (camera.Project(in_camera) - m.corner.pixel).norm() > o.max_residual_sigmas * o.sigma_px) {
          m.reprojected = false;
          ++dropped;
        }
      }
      if (m.used && (pose * m.in_camera - x).norm() > o.max_residual_sigmas * o.sigma_point_mm) {
        m.used = false;
        ++dropped;
      }
    }
    for (std::size_t j = 0; j < surface[k].size(); ++j) {
      if (surface_used[k][j] &&
          std::abs(RadialError(target, pose * surface[k][j])) > o.max_residual_sigmas * o.sigma_surface_mm) {
        surface_used[k][j] = false;
        ++dropped;
      }
    }
  }
  return dropped;
}

// Final poses and each rangefinder's residuals over what the adjustment kept.
std::vector<Rigid3d> FinalPoses(const RangeBundle& range, const CylinderTarget& target, const RigCalibrationOptions& o,
                                const std::vector<PoseBlock>& poses,
                                const std::vector<std::vector<Eigen::Vector3d>>& surface,
                                const std::vector<std::vector<bool>>& surface_used, RigCalibration* calibration) {
  const std::size_t n = calibration->rangefinders.size();
  RigCalibration& c = *calibration;
  std::vector<Rigid3d> final_poses;
  for (std::size_t k = 0; k < n; ++k) {
    RangefinderCalibration& r = c.rangefinders[k];
    r.world_from_camera = o.bundle_adjust ? FromPoseBlock(poses[k]) : r.least_squares_world_from_camera;
    final_poses.push_back(r.world_from_camera);
    const Rigid3d camera_from_world = r.world_from_camera.Inverse();
    const CameraModel& camera = range.rangefinders[k].camera;
    double reprojection = 0, point = 0, surface_sum = 0;
    int n2 = 0, n3 = 0, ns = 0;
    for (std::size_t j = 0; j < r.corners.size(); ++j) {
      const CornerMeasurement& m = r.corners[j];
      const Eigen::Vector3d x = target.CornerPoint(m.corner.id);
      if (m.reprojected) {
        reprojection += (camera.Project(camera_from_world * x) - m.corner.pixel).squaredNorm();
        ++n2;
      }
      if (m.used) {
        point += (r.world_from_camera * m.in_camera - x).squaredNorm();
        ++n3;
      }
    }
    for (std::size_t j = 0; j < surface[k].size(); ++j) {
      if (!surface_used[k][j]) continue;
      const double e = RadialError(target, r.world_from_camera * surface[k][j]);
      surface_sum += e * e;
      ++ns;
    }
    r.corners_used = n3;
    r.reprojection_rms_px = n2 ? std::sqrt(reprojection / n2) : 0;
    r.point_rms_mm = n3 ? std::sqrt(point / n3) : 0;
    r.surface_rms_mm = ns ? std::sqrt(surface_sum / ns) : 0;
  }
  return final_poses;
}

}  // namespace

RigCalibration CalibrateRig(const RangeBundle& range, const std::string& range_name, const CylinderTarget& target,
                            const RigCalibrationOptions& o) {
  std::string why;
  if (!o.Check(&why)) throw InputError("calibration options: " + why);
  if (!target.Check(&why)) throw InputError("target: " + why);
  if (range.kind != CaptureKind::kCalibrationTarget) {
    throw InputError(range_name + ": kind: a subject capture, not a calibration target");
  }
  if (range.rangefinders.empty()) throw InputError(range_name + ": /rangefinders: none");
  RigCalibration c;
  c.rig_id = range.rig_id;
  c.session_id = range.session_id;
  c.target = target;
  const std::size_t n = range.rangefinders.size();
  c.rangefinders.resize(n);
  std::vector<std::vector<Eigen::Vector3d>> surface(n);

  // Step 1: detection and equation 1, per rangefinder.
  Stopwatch stopwatch;
  for (std::size_t k = 0; k < n; ++k) {
    FitRangefinder(range.rangefinders[k], range_name, target, o, &c.rangefinders[k], &surface[k]);
  }
  c.detect_s = stopwatch.Seconds();

  // Step 2: one bundle adjustment over every pose.
  stopwatch.Restart();
  std::vector<PoseBlock> poses;
  for (const RangefinderCalibration& r : c.rangefinders) poses.push_back(ToPoseBlock(r.least_squares_world_from_camera));
  std::vector<std::vector<bool>> surface_used(n);
  for (std::size_t k = 0; k < n; ++k) surface_used[k].assign(surface[k].size(), true);
  // The reprojection term: every corner but those equation 1 found inconsistent.
  for (RangefinderCalibration& r : c.rangefinders) {
    for (CornerMeasurement& m : r.corners) m.reprojected = m.inlier || !m.measured;
  }
  if (o.bundle_adjust) {
    c.solver.run = true;
    for (int solve = 0; solve < o.max_solves; ++solve) {
      const ceres::Solver::Summary summary = AdjustPoses(range, target, o, c, surface, surface_used, &poses);
      if (solve == 0) c.solver.initial_cost = summary.initial_cost;
      c.solver.final_cost = summary.final_cost;
      c.solver.iterations += int(summary.iterations.size());
      c.solver.residual_blocks = summary.num_residual_blocks;
      c.solver.termination = ceres::TerminationTypeToString(summary.termination_type);
      ++c.solver.solves;
      if (!summary.IsSolutionUsable()) {
        throw InternalError(range_name + ": bundle adjustment failed: " + summary.message);
      }
      // Drop what the solution leaves beyond max_residual_sigmas; solve again if anything went.
      const int dropped = DropOutliers(range, target, o, poses, surface, &surface_used, &c);
      c.solver.dropped_observations += dropped;
      if (dropped == 0) break;
    }
  }
  const std::vector<Rigid3d> final_poses = FinalPoses(range, target, o, poses, surface, surface_used, &c);
  // Table 1 of both solutions over the same corners: those the adjustment kept.
  std::vector<Rigid3d> ls_poses;
  for (const RangefinderCalibration& r : c.rangefinders) ls_poses.push_back(r.least_squares_world_from_camera);
  c.least_squares_table = Disagreement(c, ls_poses);
  c.bundle_adjusted_table = Disagreement(c, final_poses);
  c.bundle_adjust_s = stopwatch.Seconds();
  return c;
}

std::vector<PoseError> PoseErrors(const RigCalibration& c, const std::map<std::string, Rigid3d>& truth) {
  std::vector<PoseError> out;
  for (const RangefinderCalibration& r : c.rangefinders) {
    const auto it = truth.find(r.id);
    if (it == truth.end()) continue;
    const auto error = [&](const Rigid3d& estimate, double* deg, double* mm) {
      *deg = (estimate.Inverse() * it->second).RotationAngle() * 180 / M_PI;
      *mm = (estimate.translation - it->second.translation).norm();
    };
    PoseError e;
    e.id = r.id;
    error(r.least_squares_world_from_camera, &e.least_squares_deg, &e.least_squares_mm);
    error(r.world_from_camera, &e.bundle_adjusted_deg, &e.bundle_adjusted_mm);
    out.push_back(e);
  }
  return out;
}

}  // namespace polescan
