// Helpers for the checkpoint states' round-trip and cut-short tests: a state's bytes, a load that
// must read them all, and the check that every state cut short throws InputError and changes
// nothing.
#pragma once

#include "multilevel_mapping/common/byte_io.hpp"
#include "multilevel_mapping/common/errors.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace mlm::test {

/// The bytes that `object.saveState` writes.
template <class T>
std::vector<std::uint8_t> stateOf(const T& object) {
  bytes::Writer out;
  object.saveState(out);
  return out.data();
}

/// Loads `state` into `object`, which must read it to the end.
template <class T>
void load(T& object, const std::vector<std::uint8_t>& state) {
  bytes::Reader in(state, "test state");
  object.loadState(in);
  EXPECT_TRUE(in.atEnd());
}

/// Every state cut short (about 50 cuts, and one byte short) throws InputError and leaves
/// `target` as it was.
template <class T>
void expectCutsFail(T& target, const std::vector<std::uint8_t>& state) {
  const std::vector<std::uint8_t> before = stateOf(target);
  const std::size_t step = std::max<std::size_t>(1, state.size() / 50);
  for (std::size_t size = 0; size < state.size(); size += step) {
    bytes::Reader in(state.data(), size, "cut state");
    EXPECT_THROW(target.loadState(in), InputError) << "cut at " << size << " of " << state.size();
    ASSERT_EQ(stateOf(target), before) << "changed by the state cut at " << size;
  }
  bytes::Reader in(state.data(), state.size() - 1, "cut state");
  EXPECT_THROW(target.loadState(in), InputError);
  EXPECT_EQ(stateOf(target), before);
}

}  // namespace mlm::test
