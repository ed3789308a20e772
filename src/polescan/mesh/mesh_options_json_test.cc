#include "polescan/mesh/mesh_options_json.h"

#include <gtest/gtest.h>

#include "polescan/util/options_json_testing.h"

namespace polescan {
namespace {

TEST(MeshOptionsJson, EveryStructRoundTrips) { testing::ExpectJsonRoundTrips<MarchingOptions>({4}); }

}  // namespace
}  // namespace polescan
