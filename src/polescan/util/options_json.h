// Options structs to and from JSON, every field named once.
//
// A module lists a struct's fields in one function template, and the same
// list writes the JSON (provenance, --summary) and reads it back (an options
// file), so the two can never disagree about a field's key:
//
//   template <class Visitor>
//   void VisitFields(Visitor& visit, FuseOptions& options) {
//     POLESCAN_VISIT_FIELDS(merge_cell_mm, max_step_mm);  // plain fields, each under its own name
//     POLESCAN_VISIT_OBJECTS(slots);                  // nested options structs (their own ToJson/FromJson)
//     visit.Enum("color", options.color, {{ColorToGrey::kLuma, "luma"}, {ColorToGrey::kRefuse, "refuse"}});
//   }
//   POLESCAN_DECLARE_OPTIONS_JSON(FuseOptions)   // in the header: ToJson and FromJson
//   POLESCAN_DEFINE_OPTIONS_JSON(FuseOptions)    // in the .cc, from the list
//
// Reading: a key that is absent keeps the struct's default; a key the list
// does not name is an InputError naming it ("fuse.json: merge_cel_mm: unknown
// field"), as is a value of the wrong type or out of the field's range.
// Field types: bool, integers, double, std::string, enums (by name), nested
// options structs, and any type with ToJsonValue/FromJsonValue overloads
// taking an OptionsJsonTag (geometry/geometry_json.h: vectors, transforms).
#pragma once

#include <cstdint>
#include <initializer_list>
#include <limits>
#include <set>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "polescan/util/error.h"
#include "polescan/util/json.h"

namespace polescan {

// Selects the overloads below by argument-dependent lookup, so that overloads
// for types of other namespaces (Eigen's) declared in higher layers are found.
struct OptionsJsonTag {};

inline nlohmann::json ToJsonValue(OptionsJsonTag, bool value) { return value; }
inline nlohmann::json ToJsonValue(OptionsJsonTag, double value) { return value; }
inline nlohmann::json ToJsonValue(OptionsJsonTag, const std::string& value) { return value; }
template <class Integer, std::enable_if_t<std::is_integral_v<Integer> && !std::is_same_v<Integer, bool>, int> = 0>
nlohmann::json ToJsonValue(OptionsJsonTag, Integer value) {
  return value;
}

inline void FromJsonValue(OptionsJsonTag, const JsonField& field, bool* value) { *value = field.Bool(); }
inline void FromJsonValue(OptionsJsonTag, const JsonField& field, double* value) { *value = field.Number(); }
inline void FromJsonValue(OptionsJsonTag, const JsonField& field, std::string* value) { *value = field.String(); }
template <class Integer, std::enable_if_t<std::is_integral_v<Integer> && !std::is_same_v<Integer, bool>, int> = 0>
void FromJsonValue(OptionsJsonTag, const JsonField& field, Integer* value) {
  if constexpr (std::is_unsigned_v<Integer>) {
    // Seeds use the whole unsigned 64-bit range, beyond what Integer() reads.
    if (!field.value().is_number_unsigned()) field.Fail("expected an integer >= 0, got " + field.value().dump());
    const std::uint64_t x = field.value().get<std::uint64_t>();
    if (x > std::numeric_limits<Integer>::max()) field.Fail("value " + std::to_string(x) + " is too large");
    *value = Integer(x);
  } else {
    *value = Integer(field.IntegerIn(std::numeric_limits<Integer>::min(), std::numeric_limits<Integer>::max()));
  }
}

// Lists of numbers (a schedule of stiffnesses, say).
inline nlohmann::json ToJsonValue(OptionsJsonTag, const std::vector<double>& values) { return values; }
inline void FromJsonValue(OptionsJsonTag, const JsonField& field, std::vector<double>* values) {
  *values = field.Numbers();
}
// For the round-trip tests (util/options_json_testing.h): another value.
inline void PerturbValue(OptionsJsonTag, int salt, std::vector<double>* values) {
  for (double& v : *values) v = v * 1.25 + 0.001 * salt;
  values->push_back(0.5 + salt);
}

template <class Enum>
using EnumNames = std::initializer_list<std::pair<Enum, const char*>>;

// Writes every visited field into a JSON object.
class OptionsJsonWriter {
 public:
  template <class T>
  void operator()(const char* key, const T& value) {
    json_[key] = ToJsonValue(OptionsJsonTag{}, value);
  }
  template <class Options>
  void Object(const char* key, const Options& nested) {
    json_[key] = ToJson(nested);
  }
  template <class EnumType>
  void Enum(const char* key, const EnumType& value, EnumNames<EnumType> names) {
    for (const auto& [item, name] : names) {
      if (item == value) {
        json_[key] = name;
        return;
      }
    }
    throw InternalError(std::string("options: ") + key + ": an enum value without a name");
  }
  nlohmann::json& json() { return json_; }

 private:
  nlohmann::json json_ = nlohmann::json::object();
};

// Reads every visited field present in a JSON object, then rejects the
// members no field claimed.
class OptionsJsonReader {
 public:
  explicit OptionsJsonReader(const JsonField& object) : object_(object) {
    if (!object.IsObject()) object.Fail("expected an object of options, got " + object.value().dump());
  }
  template <class T>
  void operator()(const char* key, T& value) {
    if (const std::optional<JsonField> field = Claim(key)) FromJsonValue(OptionsJsonTag{}, *field, &value);
  }
  template <class Options>
  void Object(const char* key, Options& nested) {
    if (const std::optional<JsonField> field = Claim(key)) FromJson(*field, &nested);
  }
  template <class EnumType>
  void Enum(const char* key, EnumType& value, EnumNames<EnumType> names) {
    const std::optional<JsonField> field = Claim(key);
    if (!field) return;
    const std::string text = field->String();
    std::string list;
    for (const auto& [item, name] : names) {
      if (text == name) {
        value = item;
        return;
      }
      list += std::string(list.empty() ? "" : ", ") + "\"" + name + "\"";
    }
    field->Fail("\"" + text + "\" is not one of " + list);
  }
  void RejectUnclaimedKeys() const {
    for (const std::string& key : object_.Keys()) {
      if (claimed_.count(key) == 0) {
        throw InputError::At(object_.file(), object_.path().empty() ? key : object_.path() + "." + key,
                             "unknown field");
      }
    }
  }

 private:
  std::optional<JsonField> Claim(const char* key) {
    claimed_.insert(key);
    return object_.Optional(key);
  }
  JsonField object_;
  std::set<std::string> claimed_;
};

// The two ends of a struct's VisitFields list (found by argument-dependent
// lookup: declare it in the struct's namespace before instantiating these).
template <class Options>
nlohmann::json OptionsToJson(const Options& options) {
  OptionsJsonWriter writer;
  // VisitFields takes the struct by non-const reference so that one list
  // serves both directions; the writer only reads the fields.
  VisitFields(writer, const_cast<Options&>(options));
  return std::move(writer.json());
}

template <class Options>
void OptionsFromJson(const JsonField& object, Options* options) {
  OptionsJsonReader reader(object);
  VisitFields(reader, *options);
  reader.RejectUnclaimedKeys();
}

}  // namespace polescan

// visit("name", options.name) for each field named, in order: a field's JSON
// key is its member's name, written once. Used inside VisitFields, whose
// parameters are named visit and options. (NLOHMANN_JSON_PASTE applies a macro
// to each argument; nlohmann_json's own type macros are built on it.)
#define POLESCAN_VISIT_ONE_FIELD(field) visit(#field, options.field);
#define POLESCAN_VISIT_FIELDS(...) NLOHMANN_JSON_EXPAND(NLOHMANN_JSON_PASTE(POLESCAN_VISIT_ONE_FIELD, __VA_ARGS__))

// The whole VisitFields of a struct whose fields are all plain:
//   POLESCAN_OPTIONS_FIELDS(MarchingOptions, spacing_mm, coarse_levels, lipschitz, min_edge_fraction)
#define POLESCAN_OPTIONS_FIELDS(Options, ...)            \
  template <class Visitor>                               \
  void VisitFields(Visitor& visit, Options& options) {   \
    POLESCAN_VISIT_FIELDS(__VA_ARGS__)                   \
  }

// visit.Object("name", options.name) for each nested options struct named.
#define POLESCAN_VISIT_ONE_OBJECT(field) visit.Object(#field, options.field);
#define POLESCAN_VISIT_OBJECTS(...) NLOHMANN_JSON_EXPAND(NLOHMANN_JSON_PASTE(POLESCAN_VISIT_ONE_OBJECT, __VA_ARGS__))

// The whole VisitFields of a struct of nested options structs (named in
// parentheses) and plain fields:
//   POLESCAN_OPTIONS_OBJECTS_FIELDS(DecodeOptions, (space_code), scan_distance_mm, min_depth_mm)
#define POLESCAN_OPTIONS_OBJECTS_FIELDS(Options, objects, ...) \
  template <class Visitor>                                     \
  void VisitFields(Visitor& visit, Options& options) {         \
    POLESCAN_VISIT_OBJECTS objects                             \
    POLESCAN_VISIT_FIELDS(__VA_ARGS__)                         \
  }

// Declares ToJson and FromJson of an options struct in its module's
// *_options_json.h.
#define POLESCAN_DECLARE_OPTIONS_JSON(Options)   \
  nlohmann::json ToJson(const Options& options); \
  void FromJson(const JsonField& json, Options* options);

// Defines ToJson and FromJson of an options struct (declared in its module's
// *_options_json.h) from its VisitFields list.
#define POLESCAN_DEFINE_OPTIONS_JSON(Options)                                                  \
  nlohmann::json ToJson(const Options& options) { return OptionsToJson(options); }             \
  void FromJson(const JsonField& json, Options* options) { OptionsFromJson(json, options); }
