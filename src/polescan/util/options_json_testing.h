// For the round-trip tests of options structs (util/options_json.h):
//
//   ExpectJsonRoundTrip<FuseOptions>(15);
//
// changes every field of a default struct to another value (numbers,
// booleans, strings, enums, nested structs alike), writes it to JSON and reads
// it back into a default struct, and compares the two field by field; checks
// that the list names `expected_fields` leaf fields, and that an unknown key
// (at the top and in each nested struct) is an error naming it.
#pragma once

#include <array>
#include <string>
#include <type_traits>
#include <vector>

#include <gtest/gtest.h>

#include "polescan/util/error.h"
#include "polescan/util/json.h"
#include "polescan/util/options_json.h"

namespace polescan::testing {

// Gives every leaf field a value unlike its default, and unlike the other
// fields' (so that two fields swapped by a typo in a list do not pass).
class OptionsPerturber {
 public:
  template <class T>
  void operator()(const char*, T& value) {
    ++count_;
    if constexpr (std::is_same_v<T, bool>) {
      value = !value;
    } else if constexpr (std::is_floating_point_v<T>) {
      value = value * 1.25 + 0.5 + 0.001 * count_;
    } else if constexpr (std::is_integral_v<T>) {
      value = T(value + 1 + count_);
    } else if constexpr (std::is_same_v<T, std::string>) {
      value += "-" + std::to_string(count_);
    } else {
      PerturbValue(OptionsJsonTag{}, count_, &value);  // geometry/geometry_json.h
    }
  }
  template <class Options>
  void Object(const char*, Options& nested) {
    VisitFields(*this, nested);
  }
  template <class EnumType>
  void Enum(const char*, EnumType& value, EnumNames<EnumType> names) {
    ++count_;
    // The next name after the value's (wrapping).
    bool take_next = false;
    for (int pass = 0; pass < 2; ++pass) {
      for (const auto& [item, name] : names) {
        if (take_next) {
          value = item;
          return;
        }
        take_next = item == value;
      }
    }
  }
  int count() const { return count_; }

 private:
  int count_ = 0;
};

// Each leaf field as "path=value" (values in JSON text, which is exact for
// doubles), for a field-by-field comparison.
class OptionsCollector {
 public:
  explicit OptionsCollector(std::string prefix = "") : prefix_(std::move(prefix)) {}
  template <class T>
  void operator()(const char* key, T& value) {
    fields_.push_back(prefix_ + key + "=" + ToJsonValue(OptionsJsonTag{}, value).dump());
  }
  template <class Options>
  void Object(const char* key, Options& nested) {
    OptionsCollector inner(prefix_ + key + ".");
    VisitFields(inner, nested);
    fields_.insert(fields_.end(), inner.fields_.begin(), inner.fields_.end());
  }
  template <class EnumType>
  void Enum(const char* key, EnumType& value, EnumNames<EnumType>) {
    fields_.push_back(prefix_ + key + "=" + std::to_string(int(value)));
  }
  const std::vector<std::string>& fields() const { return fields_; }

 private:
  std::string prefix_;
  std::vector<std::string> fields_;
};

// The keys of the nested objects of a written struct, "" for the top.
inline void CollectObjectPaths(const nlohmann::json& json, const std::string& path, std::vector<std::string>* paths) {
  paths->push_back(path);
  for (auto it = json.begin(); it != json.end(); ++it) {
    if (it->is_object()) CollectObjectPaths(*it, path.empty() ? it.key() : path + "." + it.key(), paths);
  }
}

template <class Options>
std::vector<std::string> FieldsOf(Options options) {
  OptionsCollector collector;
  VisitFields(collector, options);
  return collector.fields();
}

// Reading `text` (as file `file_name`) into an Options fails with exactly `message`.
template <class Options>
void ExpectFromJsonError(const std::string& text, const std::string& file_name, const std::string& message) {
  const JsonDocument document = JsonDocument::Parse(text, file_name);
  Options ignored;
  try {
    FromJson(document.root(), &ignored);
    ADD_FAILURE() << "no error for " << text;
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), message);
  }
}

template <class Options>
void ExpectJsonRoundTrip(int expected_fields) {
  Options changed;
  OptionsPerturber perturber;
  VisitFields(perturber, changed);
  EXPECT_EQ(perturber.count(), expected_fields) << "leaf fields in the list";
  const std::vector<std::string> defaults = FieldsOf(Options());
  const std::vector<std::string> expected = FieldsOf(changed);
  for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_NE(expected[i], defaults[i]) << "not changed: " << expected[i];

  const nlohmann::json written = ToJson(changed);
  const JsonDocument document = JsonDocument::Parse(written.dump(), "options.json");
  Options read;
  FromJson(document.root(), &read);
  EXPECT_EQ(FieldsOf(read), expected);
  EXPECT_EQ(ToJson(read), written);

  std::vector<std::string> object_paths;
  CollectObjectPaths(written, "", &object_paths);
  for (const std::string& path : object_paths) {
    nlohmann::json with_typo = written;
    nlohmann::json* object = &with_typo;
    if (!path.empty()) object = &with_typo[nlohmann::json::json_pointer("/" + [&] {
      std::string pointer = path;
      for (char& c : pointer) c = c == '.' ? '/' : c;
      return pointer;
    }())];
    (*object)["no_such_option"] = 1;
    const std::string key = path.empty() ? "no_such_option" : path + ".no_such_option";
    ExpectFromJsonError<Options>(with_typo.dump(), "options.json", "options.json: " + key + ": unknown field");
  }
}

template <class T>
struct TypeTag {
  using type = T;
};

// ExpectJsonRoundTrip of each struct listed, with its count of leaf fields:
//   ExpectJsonRoundTrips<FuseOptions, SlotAlignmentOptions>({14, 8});
template <class... Options>
void ExpectJsonRoundTrips(const std::array<int, sizeof...(Options)>& expected_fields) {
  std::size_t k = 0;
  const auto one = [&](auto tag) {
    using Struct = typename decltype(tag)::type;
    SCOPED_TRACE(::testing::internal::GetTypeName<Struct>());
    ExpectJsonRoundTrip<Struct>(expected_fields[k++]);
  };
  (one(TypeTag<Options>()), ...);
}

}  // namespace polescan::testing
