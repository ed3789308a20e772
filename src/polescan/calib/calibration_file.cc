#include "polescan/calib/calibration_file.h"

#include <map>

#include "polescan/rig/rig.h"
#include "polescan/util/error.h"
#include "polescan/util/json.h"

namespace polescan {

CalibrationRecord MakeCalibrationRecord(const RigCalibration& c, const RangeBundle& range,
                                        const Provenance& provenance, const std::vector<PoseError>* truth) {
  CalibrationRecord record;
  record.rig_id = c.rig_id;
  record.session_id = c.session_id;
  record.source_range = c.source_range;
  record.source_range_sha256 = c.source_range_sha256;
  record.target = {c.target.target_id, c.target.diameter_mm, c.target.height_mm, c.target.dictionary,
                   c.target.columns,   c.target.rows,        c.target.marker_fraction};
  for (std::size_t k = 0; k < c.rangefinders.size(); ++k) {
    const RangefinderCalibration& r = c.rangefinders[k];
    const RangeImage& image = range.rangefinders[k];
    CalibrationRangefinderRecord out;
    out.id = r.id;
    out.world_from_camera = r.world_from_camera;
    out.least_squares_world_from_camera = r.least_squares_world_from_camera;
    out.nominal_world_from_camera = r.nominal_world_from_camera;
    CopyRangefinderOptics(image, &out);
    out.detection = {r.markers_found,          r.markers_rejected,
                     r.corners_from_markers,   r.corners_detected,
                     r.corners_rejected_pattern, r.corners_rejected_disagreement,
                     r.corners_rejected_identity, r.corners_measured,
                     r.corners_inlier,         r.corners_used,
                     r.surface_points};
    out.residuals = {r.least_squares_rms_mm, r.reprojection_rms_px, r.point_rms_mm, r.surface_rms_mm};
    for (const CornerMeasurement& m : r.corners) {
      out.corners.push_back(
          {m.corner.id, m.corner.pixel, m.corner.markers, m.used, m.reprojected, m.measured, m.in_camera});
    }
    record.rangefinders.push_back(std::move(out));
  }
  record.least_squares_table = c.least_squares_table;
  record.bundle_adjusted_table = c.bundle_adjusted_table;
  record.solver = c.solver;
  record.provenance = provenance;
  record.has_pose_errors = truth != nullptr;
  if (truth != nullptr) record.pose_errors = *truth;
  return record;
}

nlohmann::json CalibrationJson(const RigCalibration& c, const RangeBundle& range, const Provenance& provenance,
                               const std::vector<PoseError>* truth) {
  return CalibrationRecordJson(MakeCalibrationRecord(c, range, provenance, truth));
}

nlohmann::json IntrinsicsJson(const BoardProcamCalibration& c, const RangeImage& factory,
                              const std::vector<BoardView>& views, const Provenance& provenance) {
  nlohmann::json per_view = nlohmann::json::array();
  for (const BoardView& v : views) {
    per_view.push_back({{"id", v.id}, {"found", v.found}, {"corners", int(v.camera_px.size())},
                        {"corners_in_projector", v.usable_count()}});
  }
  nlohmann::json j = {
      {"format_name", "polescan-intrinsics"},
      {"format_version", kCalibrationFormatVersion},
      {"rangefinder", factory.id},
      {"camera", CameraModelJson(c.camera)},
      {"camera_rms_px", c.camera_rms_px},
      {"views_used", c.views},
      {"corners_used", c.corners},
      {"projector_calibrated", c.has_projector},
      {"views", per_view},
      {"factory", {{"camera", CameraModelJson(factory.camera)}, {"projector", CameraModelJson(factory.projector.lens)},
                   {"camera_from_projector", MatrixRowsJson(factory.camera_from_projector)}}},
      {"provenance", provenance.ToJson()},
  };
  if (c.has_projector) {
    j["projector"] = CameraModelJson(c.projector);
    j["projector_rms_px"] = c.projector_rms_px;
    j["stereo_rms_px"] = c.stereo_rms_px;
    j["projector_corners_used"] = c.projector_corners;
    j["camera_from_projector"] = MatrixRowsJson(c.camera_from_projector);
  }
  return j;
}

ColmapModel CalibrationColmapModel(const RigCalibration& c, const RangeBundle& range) {
  ColmapModel model;
  std::map<int, std::pair<double, int>> error;  // corner id -> sum of reprojection errors, observations
  for (std::size_t k = 0; k < c.rangefinders.size(); ++k) {
    const RangefinderCalibration& r = c.rangefinders[k];
    const CameraModel& camera = range.rangefinders[k].camera;
    ColmapImage image{r.id, camera, r.world_from_camera, {}};
    const Rigid3d camera_from_world = r.world_from_camera.Inverse();
    for (const CornerMeasurement& m : r.corners) {
      if (!m.reprojected) continue;
      image.observations.push_back({m.corner.pixel, m.corner.id});
      auto& e = error[m.corner.id];
      e.first += (camera.Project(camera_from_world * c.target.CornerPoint(m.corner.id)) - m.corner.pixel).norm();
      ++e.second;
    }
    model.images.push_back(std::move(image));
  }
  for (const auto& [id, e] : error) {
    model.points.push_back({id, c.target.CornerPoint(id), {255, 255, 255}, e.first / e.second});
  }
  return model;
}

}  // namespace polescan
