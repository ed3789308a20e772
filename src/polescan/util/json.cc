#include "polescan/util/json.h"

#include <algorithm>
#include <cmath>

#include "polescan/util/atomic_file.h"
#include "polescan/util/error.h"

namespace polescan {
namespace {

std::string Describe(const nlohmann::json& value) {
  std::string text = value.dump();
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return text;
}

}  // namespace

void JsonField::Fail(const std::string& message) const {
  throw InputError::At(file_, path_.empty() ? "(root)" : path_, message);
}

void JsonField::RequireObject() const {
  if (!value_->is_object()) Fail("expected an object, got " + Describe(*value_));
}

void JsonField::RequireArray() const {
  if (!value_->is_array()) Fail("expected an array, got " + Describe(*value_));
}

bool JsonField::Has(const std::string& key) const { return value_->is_object() && value_->contains(key); }

JsonField JsonField::operator[](const std::string& key) const {
  RequireObject();
  const std::string child_path = path_.empty() ? key : path_ + "." + key;
  auto it = value_->find(key);
  if (it == value_->end()) throw InputError::At(file_, child_path, "required field is missing");
  return JsonField(&*it, file_, child_path);
}

std::optional<JsonField> JsonField::Optional(const std::string& key) const {
  RequireObject();
  if (!value_->contains(key)) return std::nullopt;
  return (*this)[key];
}

JsonField JsonField::At(std::size_t index) const {
  RequireArray();
  const std::string child_path = path_ + "[" + std::to_string(index) + "]";
  if (index >= value_->size()) throw InputError::At(file_, child_path, "index out of range");
  return JsonField(&(*value_)[index], file_, child_path);
}

std::vector<JsonField> JsonField::Items() const {
  std::vector<JsonField> items;
  if (value_->is_array()) {
    for (std::size_t i = 0; i < value_->size(); ++i) items.push_back(At(i));
  } else {
    RequireObject();
    for (const std::string& key : Keys()) items.push_back((*this)[key]);
  }
  return items;
}

std::vector<std::string> JsonField::Keys() const {
  RequireObject();
  std::vector<std::string> keys;
  for (auto it = value_->begin(); it != value_->end(); ++it) keys.push_back(it.key());
  return keys;
}

std::size_t JsonField::Size() const {
  if (!value_->is_array() && !value_->is_object()) Fail("expected an array or object, got " + Describe(*value_));
  return value_->size();
}

double JsonField::Number() const {
  if (!value_->is_number()) Fail("expected a number, got " + Describe(*value_));
  const double x = value_->get<double>();
  if (!std::isfinite(x)) Fail("expected a finite number");
  return x;
}

double JsonField::NumberIn(double lo, double hi) const {
  const double x = Number();
  if (x < lo || x > hi) {
    Fail("value " + Describe(*value_) + " is outside [" + Describe(lo) + ", " + Describe(hi) + "]");
  }
  return x;
}

std::int64_t JsonField::Integer() const {
  if (!value_->is_number_integer()) Fail("expected an integer, got " + Describe(*value_));
  return value_->get<std::int64_t>();
}

std::int64_t JsonField::IntegerIn(std::int64_t lo, std::int64_t hi) const {
  const std::int64_t x = Integer();
  if (x < lo || x > hi) Fail("value " + std::to_string(x) + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return x;
}

bool JsonField::Bool() const {
  if (!value_->is_boolean()) Fail("expected true or false, got " + Describe(*value_));
  return value_->get<bool>();
}

std::string JsonField::String() const {
  if (!value_->is_string()) Fail("expected a string, got " + Describe(*value_));
  return value_->get<std::string>();
}

std::string JsonField::OneOf(std::initializer_list<const char*> allowed) const {
  const std::string text = String();
  std::string list;
  for (const char* option : allowed) {
    if (text == option) return text;
    list += std::string(list.empty() ? "" : ", ") + "\"" + option + "\"";
  }
  Fail("\"" + text + "\" is not one of " + list);
}

std::vector<double> JsonField::Numbers(int count) const {
  RequireArray();
  if (count >= 0 && value_->size() != static_cast<std::size_t>(count)) {
    Fail("expected " + std::to_string(count) + " numbers, got " + std::to_string(value_->size()));
  }
  std::vector<double> numbers;
  for (std::size_t i = 0; i < value_->size(); ++i) numbers.push_back(At(i).Number());
  return numbers;
}

void JsonField::RejectUnknownKeys(std::initializer_list<const char*> allowed) const {
  RequireObject();
  for (auto it = value_->begin(); it != value_->end(); ++it) {
    const bool known = std::any_of(allowed.begin(), allowed.end(), [&](const char* a) { return it.key() == a; });
    if (!known) {
      throw InputError::At(file_, path_.empty() ? it.key() : path_ + "." + it.key(), "unknown field");
    }
  }
}

JsonDocument JsonDocument::Parse(const std::string& text, const std::string& name) {
  JsonDocument doc;
  doc.name_ = name;
  try {
    doc.json_ = std::make_shared<nlohmann::json>(nlohmann::json::parse(text));
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError::At(name, "", std::string("not valid JSON: ") + e.what());
  }
  return doc;
}

JsonDocument JsonDocument::Load(const std::string& path) { return Parse(ReadFileToString(path), path); }

std::string CanonicalJson(const nlohmann::json& value) {
  // nlohmann::json objects are std::map-ordered (sorted keys) and dump() prints
  // doubles in shortest round-trip form, so dump() is canonical.
  return value.dump();
}

}  // namespace polescan
