#include "polescan/util/error.h"

namespace polescan {

std::string JoinLocation(const std::string& file, const std::string& field, const std::string& message) {
  std::string out;
  if (!file.empty()) out += file + ": ";
  if (!field.empty()) out += field + ": ";
  return out + message;
}

InputError InputError::At(const std::string& file, const std::string& field, const std::string& message) {
  return InputError(JoinLocation(file, field, message));
}

void Require(bool condition, const std::string& message) {
  if (!condition) throw InputError(message);
}

}  // namespace polescan
