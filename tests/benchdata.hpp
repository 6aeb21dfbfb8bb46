// Where the shared third-party benchmark data lies, for tests that run on it when it is there.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>

namespace mlm::test {

/// $MLM_BENCHDATA, or `<source>/../shared/benchdata`; nullopt when that folder is absent. Use:
///   const auto data = benchdataDir();
///   if (!data) GTEST_SKIP() << kBenchdataAbsent;
inline std::optional<std::string> benchdataDir() {
  const char* env = std::getenv("MLM_BENCHDATA");
  const std::string dir = env && *env ? std::string(env) : std::string(MLM_SOURCE_DIR) +
                                                               "/../shared/benchdata";
  if (!std::filesystem::is_directory(dir)) return std::nullopt;
  return dir;
}

inline constexpr const char* kBenchdataAbsent =
    "benchmark data absent: set MLM_BENCHDATA or provide <source>/../shared/benchdata";

}  // namespace mlm::test
