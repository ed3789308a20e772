// The one exception family of polescan.
//
// InputError: the input (a file, a field, an option) is bad or a documented
// precondition does not hold. The message names the file and the field, dataset
// or option, so the user can fix it. CLIs exit with code 2.
// InternalError: polescan itself failed (a bug, an I/O failure the user could
// not have prevented). CLIs exit with code 1.
#pragma once

#include <stdexcept>
#include <string>

namespace polescan {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class InputError : public Error {
 public:
  using Error::Error;
  // "<file>: <field>: <message>"; an empty file or field is left out.
  static InputError At(const std::string& file, const std::string& field, const std::string& message);
};

class InternalError : public Error {
 public:
  using Error::Error;
};

// Throws InputError(message) when !condition. For option and argument checks.
void Require(bool condition, const std::string& message);

// "<file>: <field>: <message>" with empty parts left out.
std::string JoinLocation(const std::string& file, const std::string& field, const std::string& message);

}  // namespace polescan
