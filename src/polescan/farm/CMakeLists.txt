polescan_add_module(NAME farm
  SOURCES hash_cache.cc process.cc results.cc stage_runner.cc study.cc verify.cc
  DEPS polescan::bundle polescan::measure polescan::util nlohmann_json::nlohmann_json fmt::fmt)

polescan_add_tests(MODULE farm DEPS polescan::farm NAMES farm)
