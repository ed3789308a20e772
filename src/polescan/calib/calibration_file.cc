#include "polescan/calib/calibration_file.h"

#include <map>

#include "polescan/util/error.h"
#include "polescan/util/json.h"

namespace polescan {

namespace {

nlohmann::json RowJson(const DisagreementRow& r) {
  nlohmann::json j = {{"points", r.points}, {"mean_mm", r.mean_mm}, {"sd_mm", r.sd_mm}, {"max_mm", r.max_mm}};
  if (!r.a.empty()) j["rangefinders"] = {r.a, r.b};
  return j;
}

nlohmann::json TableJson(const DisagreementTable& t) {
  nlohmann::json pairs = nlohmann::json::array();
  for (const DisagreementRow& r : t.pairs) pairs.push_back(RowJson(r));
  nlohmann::json j = RowJson(t.total);
  j["pairs"] = pairs;
  return j;
}

}  // namespace

nlohmann::json CalibrationJson(const RigCalibration& c, const RangeBundle& range, const Provenance& provenance,
                               const std::vector<PoseError>* truth) {
  nlohmann::json rangefinders = nlohmann::json::array();
  for (std::size_t k = 0; k < c.rangefinders.size(); ++k) {
    const RangefinderCalibration& r = c.rangefinders[k];
    const RangeImage& image = range.rangefinders[k];
    nlohmann::json corners = nlohmann::json::array();
    for (const CornerMeasurement& m : r.corners) {
      nlohmann::json j = {{"id", m.corner.id}, {"pixel", {m.corner.pixel.x(), m.corner.pixel.y()}},
                          {"markers", m.corner.markers}, {"used", m.used},
                          {"reprojected", m.reprojected}};
      if (m.measured) j["in_camera_mm"] = {m.in_camera.x(), m.in_camera.y(), m.in_camera.z()};
      corners.push_back(j);
    }
    rangefinders.push_back({
        {"id", r.id},
        {"world_from_camera", MatrixRowsJson(r.world_from_camera)},
        {"least_squares_world_from_camera", MatrixRowsJson(r.least_squares_world_from_camera)},
        {"nominal_world_from_camera", MatrixRowsJson(r.nominal_world_from_camera)},
        {"camera", CameraModelJson(image.camera)},
        {"projector", {{"kind", ToString(image.projector.kind)}, {"coded_axes", ToString(image.projector.coded_axes)},
                       {"lens", CameraModelJson(image.projector.lens)}}},
        {"camera_from_projector", MatrixRowsJson(image.camera_from_projector)},
        {"intrinsics_refined", false},
        {"detection", {{"markers_found", r.markers_found}, {"markers_rejected", r.markers_rejected},
                       {"corners_from_markers", r.corners_from_markers}, {"corners_detected", r.corners_detected},
                       {"corners_rejected_pattern", r.corners_rejected_pattern},
                       {"corners_rejected_disagreement", r.corners_rejected_disagreement},
                       {"corners_rejected_identity", r.corners_rejected_identity},
                       {"corners_measured", r.corners_measured}, {"corners_inlier", r.corners_inlier},
                       {"corners_used", r.corners_used}, {"surface_points", r.surface_points}}},
        {"residuals", {{"least_squares_rms_mm", r.least_squares_rms_mm}, {"reprojection_rms_px", r.reprojection_rms_px},
                       {"point_rms_mm", r.point_rms_mm}, {"surface_rms_mm", r.surface_rms_mm}}},
        {"corners", corners},
    });
  }
  nlohmann::json j = {
      {"format_name", kCalibrationFormatName},
      {"format_version", kCalibrationFormatVersion},
      {"rig_id", c.rig_id},
      {"session_id", c.session_id},
      {"source_range", c.source_range},
      {"source_range_sha256", c.source_range_sha256},
      {"target", {{"target_id", c.target.target_id}, {"kind", "cylinder"}, {"diameter_mm", c.target.diameter_mm},
                  {"height_mm", c.target.height_mm},
                  {"chart", {{"dictionary", c.target.dictionary}, {"columns", c.target.columns},
                             {"rows", c.target.rows}, {"marker_fraction", c.target.marker_fraction}}}}},
      {"world_frame", "the target's: +Z up the cylinder's axis from the floor, +X through the chart's column 0"},
      {"rangefinders", rangefinders},
      {"table1", {{"least_squares", TableJson(c.least_squares_table)},
                  {"bundle_adjusted", TableJson(c.bundle_adjusted_table)}}},
      {"solver", {{"run", c.solver.run}, {"solves", c.solver.solves}, {"iterations", c.solver.iterations},
                  {"residual_blocks", c.solver.residual_blocks}, {"dropped_observations", c.solver.dropped_observations},
                  {"initial_cost", c.solver.initial_cost}, {"final_cost", c.solver.final_cost},
                  {"termination", c.solver.termination}}},
      {"provenance", provenance.ToJson()},
  };
  if (truth != nullptr) {
    nlohmann::json errors = nlohmann::json::array();
    for (const PoseError& e : *truth) {
      errors.push_back({{"id", e.id},
                        {"least_squares", {{"rotation_deg", e.least_squares_deg}, {"position_mm", e.least_squares_mm}}},
                        {"bundle_adjusted", {{"rotation_deg", e.bundle_adjusted_deg}, {"position_mm", e.bundle_adjusted_mm}}}});
    }
    j["pose_error_against_truth"] = errors;
  }
  return j;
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
