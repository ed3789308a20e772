#include "polescan/util/version.h"

#ifndef POLESCAN_VERSION
#error "POLESCAN_VERSION must be defined by the build"
#endif

namespace polescan {

const char* Version() { return POLESCAN_VERSION; }

std::string VersionLine(const std::string& tool) {
  return "polescan-" + tool + " " + Version() + " (" + GitRevision() + ")";
}

}  // namespace polescan
