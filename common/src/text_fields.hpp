// Whitespace-separated text fields and locale-independent numbers, for the log and relation
// readers. Private to mlm_logs.
#pragma once

#include <algorithm>
#include <charconv>
#include <cmath>
#include <optional>
#include <string_view>
#include <system_error>
#include <vector>

namespace mlm::detail {

/// The fields of a line split at spaces, tabs, CR and LF.
inline std::vector<std::string_view> splitFields(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t begin = 0;
  while ((begin = line.find_first_not_of(" \t\r\n", begin)) != std::string_view::npos) {
    const std::size_t end = std::min(line.find_first_of(" \t\r\n", begin), line.size());
    fields.push_back(line.substr(begin, end - begin));
    begin = end;
  }
  return fields;
}

/// The whole of `text` as a finite number, correctly rounded to the nearest double and
/// independent of the locale (a stamp such as "976052890.244111" must reach the nearest double:
/// relation files are matched to it); nullopt otherwise.
inline std::optional<double> parseNumber(std::string_view text) {
  double value = 0.0;
  const char* const end = text.data() + text.size();
  const auto [stop, error] = std::from_chars(text.data(), end, value);
  if (error != std::errc() || stop != end || !std::isfinite(value)) return std::nullopt;
  return value;
}

}  // namespace mlm::detail
