// Small helpers shared by the unit tests.
#pragma once

#include "multilevel_mapping/common/errors.hpp"

#include <functional>
#include <string>

namespace mlm::test {

/// The message of the InputError that `action` throws, or a note that it threw none.
inline std::string inputErrorOf(const std::function<void()>& action) {
  try {
    action();
  } catch (const InputError& e) {
    return e.what();
  }
  return "<no InputError thrown>";
}

/// Whether `text` contains `part`.
inline bool has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

}  // namespace mlm::test
