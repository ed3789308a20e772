// Logging goes to stderr through spdlog; stdout is kept for results
// (summaries, JSON). Levels: "error", "warn", "info", "debug".
#pragma once

#include <string>

#include <spdlog/spdlog.h>

namespace polescan {

// Sets the level and the "polescan-<tool>: level: message" pattern.
// Throws InputError on an unknown level.
void ConfigureLogging(const std::string& tool, const std::string& level);

}  // namespace polescan
