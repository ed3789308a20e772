#include "polescan/util/time.h"

#include <cctype>
#include <ctime>

namespace polescan {

std::string UtcIso8601(std::int64_t seconds_since_epoch) {
  const std::time_t t = static_cast<std::time_t>(seconds_since_epoch);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buffer;
}

std::string UtcNowIso8601() { return UtcIso8601(std::time(nullptr)); }

bool IsUtcIso8601(const std::string& text) {
  // YYYY-MM-DDTHH:MM:SS[.fraction]Z
  const std::string pattern = "dddd-dd-ddTdd:dd:dd";
  if (text.size() < pattern.size() + 1 || text.back() != 'Z') return false;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    if (pattern[i] == 'd' ? !std::isdigit(static_cast<unsigned char>(text[i])) : text[i] != pattern[i]) return false;
  }
  std::size_t i = pattern.size();
  if (text[i] == '.') {
    ++i;
    if (i + 1 >= text.size()) return false;
    for (; i + 1 < text.size(); ++i) {
      if (!std::isdigit(static_cast<unsigned char>(text[i]))) return false;
    }
  }
  if (i + 1 != text.size()) return false;
  const int month = std::stoi(text.substr(5, 2)), day = std::stoi(text.substr(8, 2));
  const int hour = std::stoi(text.substr(11, 2)), minute = std::stoi(text.substr(14, 2));
  const int second = std::stoi(text.substr(17, 2));
  return month >= 1 && month <= 12 && day >= 1 && day <= 31 && hour <= 23 && minute <= 59 && second <= 60;
}

}  // namespace polescan
