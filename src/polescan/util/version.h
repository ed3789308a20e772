// Version of polescan and of the source it was built from. A tool's version
// changes when its command line or its output changes; the git revision is
// recorded in every output's provenance.
#pragma once

#include <string>

namespace polescan {

// Semantic version of the polescan release (also the CMake project version).
const char* Version();
// `git describe --always --dirty` of the source tree at build time, or "unknown".
const char* GitRevision();
// "polescan-<tool> <version> (<git revision>)", for --version.
std::string VersionLine(const std::string& tool);

}  // namespace polescan
