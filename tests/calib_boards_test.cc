// Intrinsics from simulated ChArUco board captures (the simulator's
// --board poses in front of one rangefinder), against the rig's true models:
// camera and projector intrinsics and camera_from_projector for a projector
// coding both axes, the camera alone for the paper's laser slit scanner.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "polescan/bundle/truth_bundle.h"
#include "polescan/calib/board_calibration.h"
#include "polescan/decode/decode_capture.h"
#include "polescan/rig/rig.h"
#include "polescan/simulate/acquire.h"
#include "polescan/simulate/subject.h"
#include "tests/support/testing.h"

namespace polescan {
namespace {

const std::string kRig = std::string(POLESCAN_SOURCE_DIR) + "/datasets/rigs/yamauchi2007.json";
const std::string kBoard = std::string(POLESCAN_SOURCE_DIR) + "/datasets/targets/charuco-8x6-60mm.json";

// The paper's rig reduced to rangefinder P1-2; with `dlp`, its laser slit
// scanner replaced by a 1024 x 768 projector coding both axes.
std::string OneRangefinderRig(const std::filesystem::path& dir, bool dlp) {
  nlohmann::json rig = nlohmann::json::parse(std::ifstream(kRig));
  nlohmann::json kept = nlohmann::json::array();
  for (const nlohmann::json& r : rig["rangefinders"]) {
    if (r["id"] == "P1-2") kept.push_back(r);
  }
  rig["rangefinders"] = kept;
  nlohmann::json poles = nlohmann::json::array();
  for (const nlohmann::json& p : rig["poles"]) {
    if (p["id"] == "P1") poles.push_back(p);
  }
  rig["poles"] = poles;
  if (dlp) {
    rig["projectors"] = {{"dlp", {{"kind", "projector"}, {"coded_axes", "uv"}, {"width", 1024}, {"height", 768},
                                  {"fx", 1300.0}, {"fy", 1300.0}, {"cx", 511.5}, {"cy", 383.5}, {"skew", 0.0},
                                  {"distortion", {0.03, 0, 0, 0, 0}}}}};
    rig["rangefinder_defaults"]["projector"] = "dlp";
    rig["sequence"] = {{"generator", "gray-code"},
                       {"axes", {{{"axis", "u"}, {"code_bits", 10}}, {{"axis", "v"}, {"code_bits", 10}}}},
                       {"inverses", true},
                       {"white_black", "last"}};
  }
  const std::string path = (dir / "rig.json").string();
  std::ofstream(path) << rig.dump(1);
  return path;
}

struct Boards {
  std::vector<BoardView> views;
  Rig rig;
  Rigid3d true_camera_from_projector;
};

Boards Capture(const std::string& name, bool dlp, int poses) {
  const std::filesystem::path dir = testing::FreshDir("calib_boards", name);
  Boards b;
  b.rig = LoadRig(OneRangefinderRig(dir, dlp));
  const CharucoBoardSpec board = LoadBoardTarget(kBoard);
  const Rangefinder& rf = b.rig.rangefinders[0];
  for (int k = 0; k < poses; ++k) {
    BoardTargetOptions target;
    target.world_from_board = BoardPoseInFrontOf(rf.world_from_camera, rf.convergence_mm, k, target);
    const std::unique_ptr<Subject> subject = MakeBoardTarget(target);
    AcquireOptions options;
    options.seed = std::uint64_t(k + 1);
    options.subject_id = fmt::format("board-{}", k);
    const std::filesystem::path bundle = dir / fmt::format("board-{}.h5", k), truth = dir / fmt::format("truth-{}", k);
    std::filesystem::create_directories(truth);
    RunAcquire(b.rig, b.rig, *subject, options, Provenance::ForTool("test"), bundle.string(), truth.string());
    DecodeSummary summary;
    const RangeBundle range = DecodeCapture(bundle.string(), DecodeOptions{}, &summary);
    b.views.push_back(MeasureCharucoBoard(range.rangefinders[0], board, BoardCalibrationOptions{}));
    b.views.back().id = fmt::format("pose {}", k);
    b.true_camera_from_projector = ReadRangeTruth((truth / "range_truth.h5").string())[0].camera_from_projector;
  }
  return b;
}

void ExpectLensNear(const CameraModel& found, const CameraModel& truth, double focal_fraction, double centre_px,
                    const char* what) {
  std::cout << fmt::format("{}: fx {:.2f} (true {:.2f}), fy {:.2f} ({:.2f}), cx {:.2f} ({:.2f}), cy {:.2f} ({:.2f}), "
                           "k1 {:.4f} ({:.4f}), k2 {:.4f} ({:.4f})\n",
                           what, found.fx, truth.fx, found.fy, truth.fy, found.cx, truth.cx, found.cy, truth.cy,
                           found.distortion[0], truth.distortion[0], found.distortion[1], truth.distortion[1]);
  EXPECT_NEAR(found.fx / truth.fx, 1, focal_fraction) << what;
  EXPECT_NEAR(found.fy / truth.fy, 1, focal_fraction) << what;
  EXPECT_NEAR(found.cx, truth.cx, centre_px) << what;
  EXPECT_NEAR(found.cy, truth.cy, centre_px) << what;
}

TEST(CalibrateBoards, ProjectorCodingBothAxes) {
  const Boards b = Capture("dlp", true, 12);
  int corners = 0;
  for (const BoardView& v : b.views) {
    EXPECT_TRUE(v.found) << v.id;
    corners += int(v.camera_px.size());
  }
  EXPECT_GE(corners, 12 * 30);  // 35 inner corners per view
  const Rangefinder& rf = b.rig.rangefinders[0];
  const BoardProcamCalibration c =
      CalibrateProcam(b.views, {rf.camera.width, rf.camera.height}, {rf.projector.lens.width, rf.projector.lens.height}, {});
  ASSERT_TRUE(c.has_projector);
  std::cout << fmt::format("{} views, {} corners ({} in the projector); RMS camera {:.3f} px, projector {:.3f} px, "
                           "stereo {:.3f} px\n",
                           c.views, c.corners, c.projector_corners, c.camera_rms_px, c.projector_rms_px, c.stereo_rms_px);
  EXPECT_LT(c.camera_rms_px, 0.15);
  EXPECT_LT(c.projector_rms_px, 0.25);
  // 12 poses centred on the optical axis at 0.85-1.1 m (BoardPoseInFrontOf) pin the focal lengths to
  // 0.1% but leave the principal points a few pixels of play (the projector sees them off-centre).
  ExpectLensNear(c.camera, rf.camera, 0.003, 2.5, "camera");
  ExpectLensNear(c.projector, rf.projector.lens, 0.003, 4.0, "projector");
  const Rigid3d error = c.camera_from_projector.Inverse() * b.true_camera_from_projector;
  const double deg = error.RotationAngle() * 180 / M_PI;
  const double mm = (c.camera_from_projector.translation - b.true_camera_from_projector.translation).norm();
  std::cout << fmt::format("camera_from_projector: {:.3f} deg, {:.2f} mm from the truth (baseline {:.0f} mm)\n", deg, mm,
                           b.true_camera_from_projector.translation.norm());
  EXPECT_LT(deg, 0.1);
  EXPECT_LT(mm, 2.0);
}

TEST(CalibrateBoards, LaserSlitScannerCalibratesTheCameraOnly) {
  const Boards b = Capture("slit", false, 8);
  const Rangefinder& rf = b.rig.rangefinders[0];
  const BoardProcamCalibration c =
      CalibrateProcam(b.views, {rf.camera.width, rf.camera.height}, {rf.projector.lens.width, rf.projector.lens.height}, {});
  EXPECT_FALSE(c.has_projector);  // one coded axis: no projector position of a corner
  std::cout << fmt::format("{} views, {} corners; RMS camera {:.3f} px\n", c.views, c.corners, c.camera_rms_px);
  EXPECT_EQ(c.views, 8);
  EXPECT_LT(c.camera_rms_px, 0.15);
  ExpectLensNear(c.camera, rf.camera, 0.003, 2.5, "camera");
}

TEST(CalibrateBoards, TooFewViewsAreNamed) {
  const Boards b = Capture("few", false, 2);
  const std::string error = testing::ErrorOf([&] { CalibrateProcam(b.views, {640, 480}, {1194, 1024}, {}); });
  EXPECT_NE(error.find("2 usable views (pose 0, pose 1), at least 3 needed"), std::string::npos) << error;
}

}  // namespace
}  // namespace polescan
