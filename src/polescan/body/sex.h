// The sex of a body: it selects the ANSUR II statistics (men and women were
// surveyed and summarised separately) and a few shape rules of the generator
// (bust for women).
#pragma once

#include <string>

namespace polescan {

enum class Sex { kMale, kFemale };

// "male" / "female".
std::string ToString(Sex sex);
// Parses "male" or "female"; throws InputError naming `field` otherwise.
Sex SexFromString(const std::string& text, const std::string& field = "sex");

}  // namespace polescan
