#include "polescan/calib/calibration_file.h"

#include <fstream>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "polescan/util/atomic_file.h"
#include "tests/support/testing.h"

namespace polescan {
namespace {

struct Fixture {
  RangeBundle range;
  RigCalibration calibration;
};

Fixture Make() {
  Fixture f;
  f.range.kind = CaptureKind::kCalibrationTarget;
  f.calibration.rig_id = "rig";
  f.calibration.session_id = "s1";
  f.calibration.target.target_id = "cyl";
  for (int k = 0; k < 2; ++k) {
    RangeImage image;
    image.id = k == 0 ? "A1" : "B1";
    image.camera.width = 640;
    image.camera.height = 480;
    image.camera.fx = 811 + k;
    image.camera.fy = 810;
    image.camera.cx = 319.5;
    image.camera.cy = 239.25;
    image.camera.distortion = {-0.08, 0.05, 0.001, 0, 0.002};
    image.projector.kind = ProjectorKind::kLaserSlitScanner;
    image.projector.coded_axes = CodedAxes::kV;
    image.projector.lens = image.camera;
    image.projector.lens.width = 1194;
    image.projector.lens.height = 1024;
    image.camera_from_projector =
        Rigid3d(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()).toRotationMatrix(), Eigen::Vector3d(0, -330, 0));
    f.range.rangefinders.push_back(image);
    RangefinderCalibration r;
    r.id = image.id;
    r.world_from_camera = Rigid3d(Eigen::AngleAxisd(1.0 + k, Eigen::Vector3d(0.2, 0.3, 1).normalized()).toRotationMatrix(),
                                  Eigen::Vector3d(900.123456789, -700 + k, 1200));
    r.least_squares_world_from_camera = r.world_from_camera;
    r.nominal_world_from_camera = r.world_from_camera;
    CornerMeasurement m;
    m.corner = {57, Eigen::Vector2d(100.25, 200.5), 2};
    m.measured = m.used = m.reprojected = m.inlier = true;
    m.in_camera = Eigen::Vector3d(10, 20, 1000);
    r.corners.push_back(m);
    f.calibration.rangefinders.push_back(r);
  }
  return f;
}

TEST(CalibrationFile, WritesAndReadsBack) {
  const Fixture f = Make();
  const std::string path = (testing::FreshDir("calib", "file") / "cal.json").string();
  WriteFileAtomically(path, CalibrationJson(f.calibration, f.range, Provenance::ForTool("test"), nullptr).dump(2));
  const CalibrationFile back = ReadCalibration(path);
  EXPECT_EQ(back.rig_id, "rig");
  EXPECT_EQ(back.session_id, "s1");
  EXPECT_EQ(back.target_id, "cyl");
  ASSERT_EQ(back.rangefinders.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    const CalibratedRangefinder& r = back.rangefinders[k];
    EXPECT_EQ(r.id, f.calibration.rangefinders[k].id);
    EXPECT_EQ(back.Find(r.id), int(k));
    EXPECT_LT((r.world_from_camera.rotation - f.calibration.rangefinders[k].world_from_camera.rotation).norm(), 1e-15);
    EXPECT_EQ(r.world_from_camera.translation, f.calibration.rangefinders[k].world_from_camera.translation);
    EXPECT_EQ(r.camera.fx, f.range.rangefinders[k].camera.fx);
    EXPECT_EQ(r.camera.cy, f.range.rangefinders[k].camera.cy);
    EXPECT_EQ(r.camera.distortion, f.range.rangefinders[k].camera.distortion);
    EXPECT_EQ(r.projector.kind, ProjectorKind::kLaserSlitScanner);
    EXPECT_EQ(r.projector.coded_axes, CodedAxes::kV);
    EXPECT_EQ(r.projector.lens.width, 1194);
    EXPECT_LT((r.camera_from_projector.translation - Eigen::Vector3d(0, -330, 0)).norm(), 1e-12);
  }
  EXPECT_EQ(back.Find("C9"), -1);
}

TEST(CalibrationFile, BadFilesNameTheField) {
  const Fixture f = Make();
  const std::string dir = testing::FreshDir("calib", "bad_file").string();
  const nlohmann::json good = CalibrationJson(f.calibration, f.range, Provenance::ForTool("test"), nullptr);
  const auto error = [&](const std::string& name, const std::function<void(nlohmann::json&)>& edit) {
    nlohmann::json j = good;
    edit(j);
    const std::string path = dir + "/" + name;
    std::ofstream(path) << j.dump();
    return testing::ErrorOf([&] { ReadCalibration(path); });
  };
  EXPECT_NE(error("name.json", [](nlohmann::json& j) { j["format_name"] = "polescan-rig"; }).find("name.json: format_name"),
            std::string::npos);
  EXPECT_NE(error("major.json", [](nlohmann::json& j) { j["format_version"] = "2.0.0"; }).find("format_version"),
            std::string::npos);
  EXPECT_NE(error("pose.json", [](nlohmann::json& j) { j["rangefinders"][1]["world_from_camera"][0][0] = 3.0; })
                .find("rangefinders[1].world_from_camera"),
            std::string::npos);
  EXPECT_NE(error("twice.json", [](nlohmann::json& j) { j["rangefinders"][1]["id"] = "A1"; }).find("appears twice"),
            std::string::npos);
  EXPECT_NE(error("k.json", [](nlohmann::json& j) { j["rangefinders"][0]["camera"]["K"][0][0] = -5.0; })
                .find("rangefinders[0].camera"),
            std::string::npos);
  EXPECT_NE(error("none.json", [](nlohmann::json& j) { j["rangefinders"] = nlohmann::json::array(); }).find("rangefinders"),
            std::string::npos);
  EXPECT_NE(error("axes.json", [](nlohmann::json& j) { j["rangefinders"][0]["projector"]["coded_axes"] = "w"; })
                .find("coded_axes"),
            std::string::npos);
}

}  // namespace
}  // namespace polescan
