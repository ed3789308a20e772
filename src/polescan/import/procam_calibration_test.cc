#include "polescan/import/procam_calibration.h"

#include <functional>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "polescan/import/internal/import_test_data.h"
#include "polescan/util/error.h"
#include "tests/support/testing.h"

namespace polescan {
namespace {

using testing::ErrorOf;

using namespace import_testing;

TEST(ProcamCalibration, ReadsTheProcamConventionWithRoration) {
  const fs::path dir = FreshDir("calibration_roration");
  const CalibrationText text;
  text.Write(dir / "cal.xml");
  const ProcamCalibration c = LoadProcamCalibration((dir / "cal.xml").string(), {});
  EXPECT_EQ(c.rotation_key, "roration");
  EXPECT_EQ(c.camera.fx, 80);
  EXPECT_EQ(c.camera.cy, 23.5);
  EXPECT_EQ(c.camera.distortion[4], 0.003);
  EXPECT_EQ(c.projector.fx, 1200);
  EXPECT_EQ(c.projector.distortion[1], 0.02);
  EXPECT_EQ(c.camera_distortion_entries, 5);
  // x_proj = R x_cam + T: the camera centre is at T in the projector frame, so
  // the projector centre in the camera frame is -R^T T.
  Eigen::Matrix3d r;
  for (int i = 0; i < 9; ++i) r(i / 3, i % 3) = text.rotation[std::size_t(i)];
  const Eigen::Vector3d t(5, -100, 10);
  EXPECT_LT((c.camera_from_projector.rotation - r.transpose()).norm(), 1e-12);
  EXPECT_LT((c.camera_from_projector.translation - (-r.transpose() * t)).norm(), 1e-9);
  // A point maps camera -> projector -> camera unchanged.
  const Eigen::Vector3d x_cam(10, 20, 1000);
  const Eigen::Vector3d x_proj = r * x_cam + t;
  EXPECT_LT((c.camera_from_projector * x_proj - x_cam).norm(), 1e-9);
}

TEST(ProcamCalibration, UnitsDirectionsKeysAndYaml) {
  const fs::path dir = FreshDir("calibration_yaml");
  // YAML, R as a Rodrigues vector under a custom key, T in metres.
  WriteText(dir / "cal.yml",
            "%YAML:1.0\n---\n"
            "K1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 100., 0., 50., 0., 100., 40., 0., 0., 1. ]\n"
            "D1: !!opencv-matrix\n   rows: 4\n   cols: 1\n   dt: d\n   data: [ 0.1, 0.01, 0., 0. ]\n"
            "K2: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: f\n   data: [ 900., 0., 400., 0., 900., 300., 0., 0., 1. ]\n"
            "D2: [ 0., 0., 0., 0., 0., 0., 0., 0. ]\n"
            "R: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [ 0., 0.2, 0. ]\n"
            "T: [ 0.3, 0., 0. ]\n");
  ProcamCalibrationOptions options;
  options.keys = {"K1", "D1", "K2", "D2", "R", "T"};
  options.translation_unit = "m";
  options.rt_direction = "projector-to-camera";
  const ProcamCalibration c = LoadProcamCalibration((dir / "cal.yml").string(), options);
  EXPECT_EQ(c.camera.distortion[0], 0.1);
  EXPECT_EQ(c.camera.distortion[4], 0);
  EXPECT_EQ(c.camera_distortion_entries, 4);
  EXPECT_EQ(c.projector_distortion_entries, 8);  // rational model with zero k4..k6: the same lens, accepted
  EXPECT_EQ(c.projector.cx, 400);
  EXPECT_LT((c.camera_from_projector.translation - Eigen::Vector3d(300, 0, 0)).norm(), 1e-9);
  EXPECT_NEAR(c.camera_from_projector.RotationAngle(), 0.2, 1e-12);
  options.translation_unit = "cm";
  EXPECT_LT((LoadProcamCalibration((dir / "cal.yml").string(), options).camera_from_projector.translation -
             Eigen::Vector3d(3, 0, 0)).norm(), 1e-9);
}

TEST(ProcamCalibration, MissingKeysNameFileAndKey) {
  const fs::path dir = FreshDir("calibration_missing");
  for (const char* key : {"cam_int", "cam_dist", "proj_int", "proj_dist", "roration", "translation"}) {
    CalibrationText text;
    text.leave_out = {key};
    text.Write(dir / "cal.xml");
    const std::string e = ErrorOf([&] { LoadProcamCalibration((dir / "cal.xml").string(), {}); });
    const std::string expected = std::string(key) == "roration" ? "cal.xml: rotation: missing (nor its misspelling roration)"
                                                                : "cal.xml: " + std::string(key) + ": missing";
    EXPECT_NE(e.find(expected), std::string::npos) << e;
    // The keys the file does have, and the option that picks another.
    EXPECT_NE(e.find("; the file has "), std::string::npos) << e;
    if (std::string(key) != "cam_int") EXPECT_NE(e.find("cam_int"), std::string::npos) << e;
    const char* flag = std::string(key) == "cam_int"      ? "--cam-int-key"
                       : std::string(key) == "cam_dist"   ? "--cam-dist-key"
                       : std::string(key) == "proj_int"   ? "--proj-int-key"
                       : std::string(key) == "proj_dist"  ? "--proj-dist-key"
                       : std::string(key) == "roration"   ? "--rotation-key"
                                                          : "--translation-key";
    EXPECT_NE(e.find(std::string(flag) + " picks another key"), std::string::npos) << e;
  }
  // A custom key that is absent: no roration fallback.
  CalibrationText text;
  text.rotation_key = "rotation";
  text.Write(dir / "cal.xml");
  ProcamCalibrationOptions options;
  options.keys.rotation = "R";
  EXPECT_NE(ErrorOf([&] { LoadProcamCalibration((dir / "cal.xml").string(), options); }).find("cal.xml: R: missing"),
            std::string::npos);
  options.keys.rotation = "rotation";
  EXPECT_EQ(LoadProcamCalibration((dir / "cal.xml").string(), options).rotation_key, "rotation");
}

TEST(ProcamCalibration, RefusesOtherLensModelsAndBadMatrices) {
  const fs::path dir = FreshDir("calibration_refuse");
  const std::string path = (dir / "cal.xml").string();
  {
    CalibrationText text;
    text.cam_dist = {0.1, 0.01, 0, 0, 0.001, 0.2, 0, 0};  // rational model, k4 = 0.2
    text.Write(path);
    const std::string e = ErrorOf([&] { LoadProcamCalibration(path, {}); });
    EXPECT_NE(e.find("cal.xml: cam_dist: 8 coefficients: OpenCV's rational lens model (k4 = 0.2); the bundle's lens "
                     "model is Brown-Conrady k1 k2 p1 p2 k3 only"),
              std::string::npos)
        << e;
  }
  {
    CalibrationText text;
    text.proj_dist = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0.01, 0};  // tilted model
    text.Write(path);
    const std::string e = ErrorOf([&] { LoadProcamCalibration(path, {}); });
    EXPECT_NE(e.find("proj_dist: 14 coefficients: OpenCV's rational + thin-prism + tilted lens model (tau_x = 0.01)"),
              std::string::npos) << e;
  }
  {
    CalibrationText text;
    text.cam_dist = {0.1, 0.01, 0};
    text.Write(path);
    EXPECT_NE(ErrorOf([&] { LoadProcamCalibration(path, {}); })
                  .find("cam_dist: expected 4 or 5 distortion coefficients (k1 k2 p1 p2 [k3]), got 3"),
              std::string::npos);
  }
  {
    CalibrationText text;
    text.proj_int = {1200, 0, 511.5, 0, 1200, 383.5, 0.1, 0, 1};
    text.Write(path);
    EXPECT_NE(ErrorOf([&] { LoadProcamCalibration(path, {}); }).find("proj_int: K must be upper triangular"),
              std::string::npos);
  }
  {
    CalibrationText text;
    text.rotation = {1, 0, 0, 0, 1, 0, 0, 0.1, 1};
    text.Write(path);
    EXPECT_NE(ErrorOf([&] { LoadProcamCalibration(path, {}); }).find("roration: not a rotation"), std::string::npos);
  }
  {
    CalibrationText text;
    text.translation = {1, 2};
    text.Write(path);
    // Written as a 3 x 1 matrix with two values: OpenCV itself refuses to read it.
    EXPECT_NE(ErrorOf([&] { LoadProcamCalibration(path, {}); }).find("cal.xml: translation: "), std::string::npos);
  }
  WriteText(dir / "junk.xml", "<not-opencv>");
  EXPECT_NE(ErrorOf([&] { LoadProcamCalibration((dir / "junk.xml").string(), {}); })
                .find("junk.xml: not an OpenCV FileStorage file"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { LoadProcamCalibration((dir / "absent.xml").string(), {}); })
                .find("absent.xml: calibration file does not exist"),
            std::string::npos);
  ProcamCalibrationOptions bad;
  bad.translation_unit = "inch";
  EXPECT_NE(ErrorOf([&] { LoadProcamCalibration(path, bad); }).find("--translation-unit \"inch\" is not mm, cm or m"),
            std::string::npos);
}

}  // namespace
}  // namespace polescan
