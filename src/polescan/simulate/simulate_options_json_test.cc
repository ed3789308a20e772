#include "polescan/simulate/simulate_options_json.h"

#include <gtest/gtest.h>

#include "polescan/util/options_json_testing.h"

namespace polescan {
namespace {

TEST(SimulateOptionsJson, EveryStructRoundTrips) {
  testing::ExpectJsonRoundTrips<SensorOptions, LightOptions, BlurOptions, RenderOptions, SwayOptions, RigErrorOptions,
                                AcquireOptions, PlanOptions, MeshPlacementOptions, SkinOptions, CylinderTargetOptions,
                                BoardTargetOptions>({5, 4, 8, 5 + 4 + 8 + 1, 7, 5, 18 + 7 + 5 + 2 + 4, 6, 3, 6, 7, 4});
}

TEST(SimulateOptionsJson, TransformMustBeRigid) {
  const JsonDocument document =
      JsonDocument::Parse(R"({"world_from_board": [[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]})", "board.json");
  BoardTargetOptions options;
  EXPECT_THROW(FromJson(document.root(), &options), InputError);
}

}  // namespace
}  // namespace polescan
