#include "polescan/util/logging.h"

#include <spdlog/sinks/stdout_color_sinks.h>

#include "polescan/util/error.h"

namespace polescan {

void ConfigureLogging(const std::string& tool, const std::string& level) {
  auto logger = spdlog::stderr_color_mt("polescan-" + tool);
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("%n: %l: %v");
  const spdlog::level::level_enum parsed = spdlog::level::from_str(level);
  if (parsed == spdlog::level::off && level != "off") {
    throw InputError("--log-level: unknown level \"" + level + "\" (error, warn, info, debug)");
  }
  spdlog::set_level(parsed);
}

}  // namespace polescan
