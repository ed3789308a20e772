#pragma once

#include <cstdint>
#include <string>

namespace polescan {

// The current time as ISO 8601 UTC with seconds, "2026-12-14T18:23:34Z".
std::string UtcNowIso8601();
// Seconds since the Unix epoch as ISO 8601 UTC.
std::string UtcIso8601(std::int64_t seconds_since_epoch);
// True when `text` is an ISO 8601 UTC time of the form above.
bool IsUtcIso8601(const std::string& text);

}  // namespace polescan
