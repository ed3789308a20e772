#include "polescan/simulate/simulate_options_json.h"

#include <gtest/gtest.h>

#include "polescan/util/options_json_testing.h"

namespace polescan {
namespace {

TEST(SimulateOptionsJson, SensorOptionsRoundTrip) { testing::ExpectJsonRoundTrip<SensorOptions>(5); }
TEST(SimulateOptionsJson, LightOptionsRoundTrip) { testing::ExpectJsonRoundTrip<LightOptions>(4); }
TEST(SimulateOptionsJson, BlurOptionsRoundTrip) { testing::ExpectJsonRoundTrip<BlurOptions>(8); }
TEST(SimulateOptionsJson, RenderOptionsRoundTrip) { testing::ExpectJsonRoundTrip<RenderOptions>(5 + 4 + 8 + 1); }
TEST(SimulateOptionsJson, SwayOptionsRoundTrip) { testing::ExpectJsonRoundTrip<SwayOptions>(7); }
TEST(SimulateOptionsJson, RigErrorOptionsRoundTrip) { testing::ExpectJsonRoundTrip<RigErrorOptions>(5); }
TEST(SimulateOptionsJson, AcquireOptionsRoundTrip) { testing::ExpectJsonRoundTrip<AcquireOptions>(18 + 7 + 5 + 2 + 4); }
TEST(SimulateOptionsJson, PlanOptionsRoundTrip) { testing::ExpectJsonRoundTrip<PlanOptions>(6); }
TEST(SimulateOptionsJson, MeshPlacementOptionsRoundTrip) { testing::ExpectJsonRoundTrip<MeshPlacementOptions>(3); }
TEST(SimulateOptionsJson, SkinOptionsRoundTrip) { testing::ExpectJsonRoundTrip<SkinOptions>(6); }
TEST(SimulateOptionsJson, CylinderTargetOptionsRoundTrip) { testing::ExpectJsonRoundTrip<CylinderTargetOptions>(7); }
TEST(SimulateOptionsJson, BoardTargetOptionsRoundTrip) { testing::ExpectJsonRoundTrip<BoardTargetOptions>(4); }

TEST(SimulateOptionsJson, TransformMustBeRigid) {
  const JsonDocument document =
      JsonDocument::Parse(R"({"world_from_board": [[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]})", "board.json");
  BoardTargetOptions options;
  EXPECT_THROW(FromJson(document.root(), &options), InputError);
}

}  // namespace
}  // namespace polescan
