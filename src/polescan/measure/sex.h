// The sex of a body: it selects which body measurements apply (ISO 8559-1
// defines some for women only), the ANSUR II statistics (men and women were
// surveyed and summarised separately) and a few shape rules of the body
// generator (bust for women).
#pragma once

#include <string>

namespace polescan {

enum class Sex { kMale, kFemale };

// "male" / "female".
std::string ToString(Sex sex);
// Parses "male" or "female"; throws InputError naming `field` otherwise.
Sex SexFromString(const std::string& text, const std::string& field = "sex");

}  // namespace polescan
