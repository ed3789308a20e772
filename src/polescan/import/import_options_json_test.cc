#include "polescan/import/import_options_json.h"

#include <gtest/gtest.h>

#include "polescan/util/options_json_testing.h"

namespace polescan {
namespace {

TEST(ImportOptionsJson, EveryStructRoundTrips) {
  testing::ExpectJsonRoundTrips<CalibrationKeys, ProcamCalibrationOptions, ImportOptions>({6, 8, 18 + 8 + 2});
}

TEST(ImportOptionsJson, UnknownEnumNameIsAnError) {
  testing::ExpectFromJsonError<ImportOptions>(R"({"color": "average"})", "import.json",
                                              "import.json: color: \"average\" is not one of \"luma\", \"refuse\"");
}

}  // namespace
}  // namespace polescan
