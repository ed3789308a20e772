# Helpers that keep every module and tool built the same way.
#
#   polescan_add_module(NAME util SOURCES a.cc b.cc DEPS fmt::fmt [PRIVATE_DEPS x])
#       a static library polescan_<NAME>; sources are relative to the calling folder.
#       Headers are included as "polescan/<module>/<file>.h".
#   polescan_add_test(MODULE util NAME sha256 SOURCES sha256_test.cc DEPS ...)
#       a GoogleTest program registered with CTest as <MODULE>/<NAME>.
#   polescan_add_tool(NAME inspect SOURCES main.cc DEPS ...)
#       the executable build/bin/polescan-<NAME>.

set(POLESCAN_WARNINGS -Wall -Wextra -Wpedantic -Wno-sign-compare)

function(polescan_add_module)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(polescan_${ARG_NAME} STATIC ${ARG_SOURCES})
  target_include_directories(polescan_${ARG_NAME} PUBLIC ${PROJECT_SOURCE_DIR}/src ${PROJECT_BINARY_DIR}/src)
  target_link_libraries(polescan_${ARG_NAME} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  target_compile_options(polescan_${ARG_NAME} PRIVATE ${POLESCAN_WARNINGS})
  add_library(polescan::${ARG_NAME} ALIAS polescan_${ARG_NAME})
endfunction()

function(polescan_add_test)
  cmake_parse_arguments(ARG "" "MODULE;NAME" "SOURCES;DEPS;LABELS" ${ARGN})
  if(NOT POLESCAN_BUILD_TESTS)
    return()
  endif()
  set(target test_${ARG_MODULE}_${ARG_NAME})
  add_executable(${target} ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR})  # tests/ helper headers
  target_compile_options(${target} PRIVATE ${POLESCAN_WARNINGS})
  target_compile_definitions(${target} PRIVATE
    POLESCAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    POLESCAN_BINARY_DIR="${PROJECT_BINARY_DIR}")
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  add_test(NAME ${ARG_MODULE}/${ARG_NAME} COMMAND ${target})
  set_tests_properties(${ARG_MODULE}/${ARG_NAME} PROPERTIES TIMEOUT 600 LABELS "${ARG_MODULE};${ARG_LABELS}")
endfunction()

# Several one-file tests of a module with the same dependencies: test NAME is
# built from NAME_test.cc.
#   polescan_add_tests(MODULE util DEPS polescan::util NAMES sha256 json)
function(polescan_add_tests)
  cmake_parse_arguments(ARG "" "MODULE" "NAMES;DEPS;LABELS" ${ARGN})
  foreach(name IN LISTS ARG_NAMES)
    polescan_add_test(MODULE ${ARG_MODULE} NAME ${name} SOURCES ${name}_test.cc DEPS ${ARG_DEPS} LABELS ${ARG_LABELS})
  endforeach()
endfunction()

function(polescan_add_tool)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;DEPS" ${ARGN})
  add_executable(polescan-${ARG_NAME} ${ARG_SOURCES})
  set_property(GLOBAL APPEND PROPERTY POLESCAN_TOOLS polescan-${ARG_NAME})
  target_link_libraries(polescan-${ARG_NAME} PRIVATE ${ARG_DEPS} polescan_tool_common)
  target_compile_options(polescan-${ARG_NAME} PRIVATE ${POLESCAN_WARNINGS})
endfunction()
