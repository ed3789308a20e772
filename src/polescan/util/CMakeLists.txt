set(git_revision_cc ${PROJECT_BINARY_DIR}/src/polescan/util/git_revision.cc)
add_custom_target(polescan_git_revision
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${git_revision_cc}
          -P ${PROJECT_SOURCE_DIR}/cmake/GitRevision.cmake
  BYPRODUCTS ${git_revision_cc}
  COMMENT "Recording the git revision")

polescan_add_module(NAME util
  SOURCES atomic_file.cc error.cc json.cc logging.cc provenance.cc random.cc sha256.cc statistics.cc time.cc version.cc
          ${git_revision_cc}
  DEPS nlohmann_json::nlohmann_json spdlog::spdlog fmt::fmt Threads::Threads)
add_dependencies(polescan_util polescan_git_revision)
target_compile_definitions(polescan_util PRIVATE POLESCAN_VERSION="${PROJECT_VERSION}")

polescan_add_tests(MODULE util DEPS polescan::util NAMES sha256 atomic_file json random statistics timer)
