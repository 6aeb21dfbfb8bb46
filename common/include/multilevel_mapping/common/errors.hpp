// The error the cores throw for bad input: files and messages that people and other programs
// hand us. The message names where the problem is (file, entry, line) and what it is.
#pragma once

#include <stdexcept>
#include <string>

namespace mlm {

/// Bad input from outside: a file, a parameter, a message. `what()` reads
/// "<where>: <problem>", e.g. "worlds/a.yaml: ramps[1]: from_level 3 does not exist".
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace mlm
