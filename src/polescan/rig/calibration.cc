#include "polescan/rig/calibration.h"

#include "polescan/geometry/geometry_json.h"
#include "polescan/util/error.h"
#include "polescan/util/json.h"

namespace polescan {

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
