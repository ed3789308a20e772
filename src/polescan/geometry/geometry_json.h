// Geometry fields of options structs in JSON (util/options_json.h):
// a vector as an array of numbers, a Rigid3d as its 4 x 4 matrix (rows),
// the form calibration files use.
#pragma once

#include <string>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "polescan/geometry/rigid3.h"
#include "polescan/util/json.h"
#include "polescan/util/options_json.h"

namespace polescan {

template <int Size>
nlohmann::json ToJsonValue(OptionsJsonTag, const Eigen::Matrix<double, Size, 1>& vector) {
  nlohmann::json array = nlohmann::json::array();
  for (int i = 0; i < Size; ++i) array.push_back(vector[i]);
  return array;
}

template <int Size>
void FromJsonValue(OptionsJsonTag, const JsonField& field, Eigen::Matrix<double, Size, 1>* vector) {
  const std::vector<double> numbers = field.Numbers(Size);
  for (int i = 0; i < Size; ++i) (*vector)[i] = numbers[std::size_t(i)];
}

inline nlohmann::json ToJsonValue(OptionsJsonTag, const Rigid3d& transform) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) {
    rows.push_back({transform.rotation(r, 0), transform.rotation(r, 1), transform.rotation(r, 2), transform.translation[r]});
  }
  rows.push_back({0.0, 0.0, 0.0, 1.0});
  return rows;
}

// An error (naming the field) unless the 4 x 4 matrix is a rigid transform;
// the numbers are kept bit for bit (no re-orthonormalisation). Calibration
// files read their transforms through it too (rig/calibration.h).
inline void FromJsonValue(OptionsJsonTag, const JsonField& field, Rigid3d* transform) {
  if (field.Size() != 4) field.Fail("expected a 4 x 4 matrix");
  Eigen::Matrix4d matrix;
  for (int r = 0; r < 4; ++r) {
    const std::vector<double> row = field.At(std::size_t(r)).Numbers(4);
    for (int c = 0; c < 4; ++c) matrix(r, c) = row[std::size_t(c)];
  }
  std::string why;
  if (!Rigid3d::FromMatrix(matrix, transform, &why)) field.Fail(why);
}

// For the round-trip tests (util/options_json_testing.h): another value.
template <int Size>
void PerturbValue(OptionsJsonTag, int salt, Eigen::Matrix<double, Size, 1>* vector) {
  for (int i = 0; i < Size; ++i) (*vector)[i] += 0.25 * (i + 1) + 0.001 * salt;
}

inline void PerturbValue(OptionsJsonTag, int salt, Rigid3d* transform) {
  const double angle = 0.1 + 0.001 * salt;
  transform->rotation = Eigen::AngleAxisd(angle, Eigen::Vector3d(0.6, 0.0, 0.8)).toRotationMatrix() * transform->rotation;
  transform->translation += Eigen::Vector3d(10.0, -20.0, 30.0 + salt);
}

}  // namespace polescan
