#include "polescan/rig/rig.h"

#include <cmath>
#include <functional>

#include <gtest/gtest.h>

#include "polescan/util/error.h"
#include "tests/support/testing.h"

namespace polescan {
namespace {

using testing::ErrorOf;

const std::string kRigs = std::string(POLESCAN_SOURCE_DIR) + "/datasets/rigs/";

TEST(Rig, PapersRig) {
  const Rig rig = LoadRig(kRigs + "yamauchi2007.json");
  EXPECT_EQ(rig.rig_id, "yamauchi2007");
  EXPECT_EQ(rig.poles.size(), 3u);
  ASSERT_EQ(rig.rangefinders.size(), 12u);
  EXPECT_EQ(rig.sequence.num_frames(), 22);
  EXPECT_EQ(rig.num_time_slots, 4);
  EXPECT_NEAR(rig.CaptureDuration(), 2.0, 1e-9);  // the paper: 0.5 s per range image, 4 slots
  for (const Rangefinder& rf : rig.rangefinders) {
    EXPECT_EQ(rf.camera.width, 640);
    EXPECT_EQ(rf.camera.height, 480);
    // Camera below the scanner, 330 mm apart.
    EXPECT_NEAR(rf.camera_from_projector.translation.norm(), 330.0, 1e-9);
    const Eigen::Vector3d projector_in_world = rf.world_from_camera * rf.camera_from_projector.translation;
    EXPECT_NEAR(projector_in_world.z() - rf.world_from_camera.translation.z(), 330.0 * std::cos(rf.tilt_rad), 1e-6);
    // 1.2 m from the rig axis (about 1 m from the body's surface), looking
    // towards it: the optical axis passes within 300 mm of the axis.
    const Eigen::Vector3d centre = rf.world_from_camera.translation;
    EXPECT_NEAR(std::hypot(centre.x(), centre.y()), 1200.0, 1.0);
    const Eigen::Vector3d axis = rf.world_from_camera.rotation.col(2);
    const Eigen::Vector2d level_axis = Eigen::Vector2d(axis.x(), axis.y()).normalized();
    const Eigen::Vector2d to_centre = -Eigen::Vector2d(centre.x(), centre.y());
    EXPECT_LT(std::abs(level_axis.x() * to_centre.y() - level_axis.y() * to_centre.x()), 300.0);
    EXPECT_GT(level_axis.dot(to_centre), 0.0);
    EXPECT_NEAR(std::asin(axis.z()), rf.tilt_rad, 1e-12);
    // The pan turns the heading about +Z.
    EXPECT_NEAR(std::atan2(level_axis.y(), level_axis.x()),
                std::remainder(rig.pole(rf.pole).heading_rad + rf.pan_rad, 2 * M_PI), 1e-9);
    // The projector's axis meets the camera's at the convergence distance.
    const Eigen::Vector3d meet = rf.camera_from_projector.translation +
                                 rf.camera_from_projector.rotation.col(2) *
                                     std::hypot(rf.convergence_mm, rf.baseline_mm);
    EXPECT_LT((meet - Eigen::Vector3d(0, 0, rf.convergence_mm)).norm(), 1e-9);
  }
}

TEST(Rig, OtherRigsAreNotTwelveRangefinders) {
  const Rig quad = LoadRig(kRigs + "quad1280.json");
  EXPECT_EQ(quad.rangefinders.size(), 16u);
  EXPECT_EQ(quad.rangefinders[0].camera.width, 1280);
  EXPECT_EQ(quad.rangefinders[0].bit_depth, 12);
  EXPECT_EQ(LoadRig(kRigs + "tiny2.json").rangefinders.size(), 2u);
}

// Applies `edit` to the paper's rig JSON and returns the parse error.
std::string ErrorAfterEdit(const std::function<void(nlohmann::json&)>& edit) {
  nlohmann::json j = JsonDocument::Load(kRigs + "yamauchi2007.json").json();
  edit(j);
  return ErrorOf([&] { ParseRig(JsonDocument::Parse(j.dump(), "rig.json")); });
}

TEST(Rig, ErrorsNameTheField) {
  EXPECT_EQ(ErrorAfterEdit([](nlohmann::json& j) { j["format_version"] = "2.0.0"; }),
            "rig.json: format_version: unsupported version \"2.0.0\" (this reader knows major version 1)");
  EXPECT_EQ(ErrorAfterEdit([](nlohmann::json& j) { j["rangefinders"][3]["pole"] = "P9"; }),
            "rig.json: rangefinders[3].pole: no pole \"P9\" in poles");
  EXPECT_EQ(ErrorAfterEdit([](nlohmann::json& j) { j["rangefinders"][5]["time_slot"] = 4; }),
            "rig.json: rangefinders[5].time_slot: value 4 is outside [0, 3]");
  EXPECT_EQ(ErrorAfterEdit([](nlohmann::json& j) { j["rangefinders"][1]["id"] = "P1-1"; }),
            "rig.json: rangefinders[1].id: rangefinder ids must be unique, non-empty and contain no '/'");
  EXPECT_EQ(ErrorAfterEdit([](nlohmann::json& j) { j["rangefinders"][0]["tilt_degs"] = 3; }),
            "rig.json: rangefinders[0].tilt_degs: unknown field");
  EXPECT_EQ(ErrorAfterEdit([](nlohmann::json& j) { j["rangefinder_defaults"].erase("baseline_mm"); }),
            "rig.json: rangefinders[0].baseline_mm: required field is missing");
  EXPECT_EQ(ErrorAfterEdit([](nlohmann::json& j) { j["cameras"]["ccd-vga-6mm"]["width"] = 20000; }),
            "rig.json: cameras.ccd-vga-6mm.width: value 20000 is outside [1, 16384]");
}

TEST(Rig, OverlappingPolesAreRefused) {
  const std::string error = ErrorAfterEdit([](nlohmann::json& j) {
    j["poles"][1]["position_mm"] = {j["poles"][0]["position_mm"][0].get<double>() - 150.0,
                                    j["poles"][0]["position_mm"][1].get<double>() + 100.0};
  });
  EXPECT_EQ(error, "rig.json: poles[1]: pole \"P2\" overlaps pole \"P1\" (footprints 300 x 265 mm)");
  // Side by side with a gap is fine.
  EXPECT_EQ(ErrorAfterEdit([](nlohmann::json& j) {
              j["poles"][1]["position_mm"] = {j["poles"][0]["position_mm"][0].get<double>(),
                                              j["poles"][0]["position_mm"][1].get<double>() + 400.0};
              j["poles"][1]["heading_deg"] = j["poles"][0]["heading_deg"];
            }),
            "(no error)");
}

}  // namespace
}  // namespace polescan
