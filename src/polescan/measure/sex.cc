#include "polescan/measure/sex.h"

#include "polescan/util/error.h"

namespace polescan {

std::string ToString(Sex sex) { return sex == Sex::kMale ? "male" : "female"; }

Sex SexFromString(const std::string& text, const std::string& field) {
  if (text == "male") return Sex::kMale;
  if (text == "female") return Sex::kFemale;
  throw InputError::At("", field, "\"" + text + "\" is not one of male, female");
}

}  // namespace polescan
