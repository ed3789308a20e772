#include "polescan/rig/calibration.h"

#include "polescan/geometry/geometry_json.h"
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

nlohmann::json CalibrationRecordJson(const CalibrationRecord& c) {
  nlohmann::json rangefinders = nlohmann::json::array();
  for (std::size_t k = 0; k < c.rangefinders.size(); ++k) {
    const CalibrationRangefinderRecord& r = c.rangefinders[k];
    const CalibrationDetectionRecord& d = r.detection;
    const CalibrationResidualsRecord& e = r.residuals;
    nlohmann::json corners = nlohmann::json::array();
    for (const CalibrationCornerRecord& m : r.corners) {
      nlohmann::json j = {{"id", m.id}, {"pixel", {m.pixel.x(), m.pixel.y()}},
                          {"markers", m.markers}, {"used", m.used},
                          {"reprojected", m.reprojected}};
      if (m.measured) j["in_camera_mm"] = {m.in_camera_mm.x(), m.in_camera_mm.y(), m.in_camera_mm.z()};
      corners.push_back(j);
    }
    rangefinders.push_back({
        {"id", r.id},
        {"world_from_camera", MatrixRowsJson(r.world_from_camera)},
        {"least_squares_world_from_camera", MatrixRowsJson(r.least_squares_world_from_camera)},
        {"nominal_world_from_camera", MatrixRowsJson(r.nominal_world_from_camera)},
        {"camera", CameraModelJson(r.camera)},
        {"projector", {{"kind", ToString(r.projector.kind)}, {"coded_axes", ToString(r.projector.coded_axes)},
                       {"lens", CameraModelJson(r.projector.lens)}}},
        {"camera_from_projector", MatrixRowsJson(r.camera_from_projector)},
        {"intrinsics_refined", false},
        {"detection", {{"markers_found", d.markers_found}, {"markers_rejected", d.markers_rejected},
                       {"corners_from_markers", d.corners_from_markers}, {"corners_detected", d.corners_detected},
                       {"corners_rejected_pattern", d.corners_rejected_pattern},
                       {"corners_rejected_disagreement", d.corners_rejected_disagreement},
                       {"corners_rejected_identity", d.corners_rejected_identity},
                       {"corners_measured", d.corners_measured}, {"corners_inlier", d.corners_inlier},
                       {"corners_used", d.corners_used}, {"surface_points", d.surface_points}}},
        {"residuals", {{"least_squares_rms_mm", e.least_squares_rms_mm}, {"reprojection_rms_px", e.reprojection_rms_px},
                       {"point_rms_mm", e.point_rms_mm}, {"surface_rms_mm", e.surface_rms_mm}}},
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
      {"provenance", c.provenance.ToJson()},
  };
  if (c.has_pose_errors) {
    nlohmann::json errors = nlohmann::json::array();
    for (const PoseError& e : c.pose_errors) {
      errors.push_back({{"id", e.id},
                        {"least_squares", {{"rotation_deg", e.least_squares_deg}, {"position_mm", e.least_squares_mm}}},
                        {"bundle_adjusted", {{"rotation_deg", e.bundle_adjusted_deg}, {"position_mm", e.bundle_adjusted_mm}}}});
    }
    j["pose_error_against_truth"] = errors;
  }
  return j;
}

int CalibrationFile::Find(const std::string& id) const {
  for (std::size_t k = 0; k < rangefinders.size(); ++k) {
    if (rangefinders[k].id == id) return int(k);
  }
  return -1;
}

nlohmann::json CameraModelJson(const CameraModel& c) {
  const Eigen::Matrix3d k = c.K();
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) rows.push_back({k(r, 0), k(r, 1), k(r, 2)});
  return {{"width", c.width}, {"height", c.height}, {"K", rows},
          {"distortion", {c.distortion[0], c.distortion[1], c.distortion[2], c.distortion[3], c.distortion[4]}}};
}

CameraModel CameraModelFromJson(const JsonField& f) {
  f.RejectUnknownKeys({"width", "height", "K", "distortion"});
  CameraModel c;
  c.width = int(f["width"].IntegerIn(1, 100000));
  c.height = int(f["height"].IntegerIn(1, 100000));
  Eigen::Matrix3d k;
  const JsonField rows = f["K"];
  if (rows.Size() != 3) rows.Fail("expected 3 rows");
  for (int r = 0; r < 3; ++r) {
    const std::vector<double> row = rows.At(std::size_t(r)).Numbers(3);
    for (int q = 0; q < 3; ++q) k(r, q) = row[std::size_t(q)];
  }
  std::string why;
  if (!c.SetK(k, &why)) f["K"].Fail(why);
  const std::vector<double> d = f["distortion"].Numbers(5);
  for (int q = 0; q < 5; ++q) c.distortion[std::size_t(q)] = d[std::size_t(q)];
  why = c.Validate();
  if (!why.empty()) f.Fail(why);
  return c;
}

Rigid3d RigidFromJson(const JsonField& f) {
  Rigid3d out;
  FromJsonValue(OptionsJsonTag{}, f, &out);
  return out;
}

CalibrationFile ReadCalibration(const std::string& path) {
  const JsonDocument doc = JsonDocument::Load(path);
  const JsonField root = doc.root();
  if (root["format_name"].String() != kCalibrationFormatName) {
    root["format_name"].Fail(std::string("expected \"") + kCalibrationFormatName + "\"");
  }
  const std::string version = root["format_version"].String();
  if (version.rfind("1.", 0) != 0) root["format_version"].Fail("major version " + version + " is not 1");
  CalibrationFile f;
  f.rig_id = root["rig_id"].String();
  f.session_id = root["session_id"].String();
  f.target_id = root["target"]["target_id"].String();
  for (const JsonField& r : root["rangefinders"].Items()) {
    CalibratedRangefinder c;
    c.id = r["id"].String();
    if (f.Find(c.id) >= 0) r["id"].Fail("rangefinder " + c.id + " appears twice");
    c.world_from_camera = RigidFromJson(r["world_from_camera"]);
    c.camera = CameraModelFromJson(r["camera"]);
    const JsonField p = r["projector"];
    if (!ProjectorKindFromString(p["kind"].String(), &c.projector.kind)) p["kind"].Fail("unknown projector kind");
    if (!CodedAxesFromString(p["coded_axes"].String(), &c.projector.coded_axes)) p["coded_axes"].Fail("expected u, v or uv");
    c.projector.lens = CameraModelFromJson(p["lens"]);
    c.camera_from_projector = RigidFromJson(r["camera_from_projector"]);
    f.rangefinders.push_back(c);
  }
  if (f.rangefinders.empty()) root["rangefinders"].Fail("no rangefinder");
  return f;
}

}  // namespace polescan
