// The metadata of a capture through datasets/rigs/tiny2.json (2 rangefinders
// of a few hundred pixels), dated and named for tests.
#pragma once

#include <string>

#include "polescan/bundle/capture_bundle.h"
#include "polescan/rig/rig.h"

namespace polescan::testing {

inline CaptureMetadata TinyCaptureMetadata(const std::string& writer) {
  CaptureHeader header;
  header.created_utc = "2026-12-14T10:00:00Z";
  header.writer = writer;
  header.subject_id = "S001";
  header.session_id = "session-1";
  return MakeCaptureMetadata(LoadRig(std::string(POLESCAN_SOURCE_DIR) + "/datasets/rigs/tiny2.json"), header,
                             Provenance::ForTool(writer));
}

}  // namespace polescan::testing
