// What every fuzz target shares: the input written to a file (the parsers under test read files,
// as the programs that use them do) and the rule that bad input may only ever be an InputError.
#pragma once

#include "multilevel_mapping/common/errors.hpp"

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

namespace mlm::fuzz {

/// A folder of this process's own under $TMPDIR (or /tmp), emptied at exit.
inline const std::filesystem::path& scratchDir() {
  static const std::filesystem::path dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    std::filesystem::path path = std::filesystem::path(tmp ? tmp : "/tmp") /
                                 ("mlm_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(path);
    std::atexit([] { std::filesystem::remove_all(scratchDir()); });
    return path;
  }();
  return dir;
}

/// Writes `size` bytes at `data` to `name` in the scratch folder; returns the path.
inline std::string writeFile(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path path = scratchDir() / name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path.string();
}

inline std::string writeFile(const std::string& name, const std::string& text) {
  return writeFile(name, reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
}

/// Runs `parse`: an InputError is the expected answer to bad input; any other exception is a
/// bug the fuzzer must report, so it aborts with the exception's text. With MLM_FUZZ_VERBOSE
/// set, prints what each input got (to see why a seed is rejected).
template <class Parse>
void expectOnlyInputError(const char* target, Parse&& parse) {
  static const bool verbose = std::getenv("MLM_FUZZ_VERBOSE") != nullptr;
  try {
    parse();
    if (verbose) std::fprintf(stderr, "%s: accepted\n", target);
  } catch (const InputError& e) {
    if (verbose) std::fprintf(stderr, "%s: InputError: %s\n", target, e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: not an InputError: %s\n", target, e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "%s: a non-std exception escaped\n", target);
    std::abort();
  }
}

}  // namespace mlm::fuzz
