// Reading JSON files with errors that name the file and the field.
//
//   JsonDocument doc = JsonDocument::Load("rig.json");
//   JsonField root = doc.root();
//   double tilt = root["rangefinders"].At(3)["tilt_deg"].Number();
//   // on a bad value: InputError "rig.json: rangefinders[3].tilt_deg: expected a number, got \"ten\""
#pragma once

#include <cstdint>
#include <initializer_list>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace polescan {

class JsonField {
 public:
  JsonField(const nlohmann::json* value, std::string file, std::string path)
      : value_(value), file_(std::move(file)), path_(std::move(path)) {}

  const nlohmann::json& value() const { return *value_; }
  const std::string& file() const { return file_; }
  // The field's path from the document root, "rangefinders[3].tilt_deg" ("" for the root).
  const std::string& path() const { return path_; }

  bool Has(const std::string& key) const;
  // A required member of an object: an error naming it when absent.
  JsonField operator[](const std::string& key) const;
  // A member that may be absent.
  std::optional<JsonField> Optional(const std::string& key) const;
  // An element of an array (an error when out of range).
  JsonField At(std::size_t index) const;
  // The elements of an array, or the members of an object (in key order).
  std::vector<JsonField> Items() const;
  std::vector<std::string> Keys() const;
  std::size_t Size() const;

  bool IsObject() const { return value_->is_object(); }
  bool IsArray() const { return value_->is_array(); }
  bool IsString() const { return value_->is_string(); }
  bool IsNumber() const { return value_->is_number(); }

  // A finite number; the *In variants also check lo <= x <= hi.
  double Number() const;
  double NumberIn(double lo, double hi) const;
  std::int64_t Integer() const;
  std::int64_t IntegerIn(std::int64_t lo, std::int64_t hi) const;
  bool Bool() const;
  std::string String() const;
  // A string that must be one of `allowed`.
  std::string OneOf(std::initializer_list<const char*> allowed) const;
  // An array of exactly `count` finite numbers (any count when count < 0).
  std::vector<double> Numbers(int count = -1) const;

  // An error on unknown members catches typos ("tilt_degs") instead of ignoring them.
  void RejectUnknownKeys(std::initializer_list<const char*> allowed) const;
  [[noreturn]] void Fail(const std::string& message) const;

 private:
  void RequireObject() const;
  void RequireArray() const;
  const nlohmann::json* value_;
  std::string file_;
  std::string path_;
};

class JsonDocument {
 public:
  // Parses a file; a syntax error is an InputError naming the file and byte offset.
  static JsonDocument Load(const std::string& path);
  static JsonDocument Parse(const std::string& text, const std::string& name);
  JsonField root() const { return JsonField(json_.get(), name_, ""); }
  const nlohmann::json& json() const { return *json_; }

 private:
  std::string name_;
  std::shared_ptr<nlohmann::json> json_;
};

// Canonical text of a JSON value: sorted keys, no spaces, numbers in
// shortest round-trip form. Used where bytes must be reproducible.
std::string CanonicalJson(const nlohmann::json& value);

}  // namespace polescan
