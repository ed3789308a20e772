// Test helper: EXPECT_EQ(a.f, b.f) for each member expression f named, with
// f's text in the failure message:
//
//   POLESCAN_EXPECT_FIELDS_EQ(read, written, subject_id, camera.K(), camera_from_projector.ToMatrix());
#pragma once

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#define POLESCAN_EXPECT_ONE_FIELD_EQ(field) EXPECT_EQ(polescan_fields_a.field, polescan_fields_b.field) << #field;
#define POLESCAN_EXPECT_FIELDS_EQ(a, b, ...)                                                        \
  do {                                                                                              \
    const auto& polescan_fields_a = (a);                                                            \
    const auto& polescan_fields_b = (b);                                                            \
    NLOHMANN_JSON_EXPAND(NLOHMANN_JSON_PASTE(POLESCAN_EXPECT_ONE_FIELD_EQ, __VA_ARGS__))            \
  } while (false)
