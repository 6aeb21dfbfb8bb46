// Little-endian byte writing and bounds-checked reading: the link's packets and the base
// station's checkpoints. Header-only.
#pragma once

#include "multilevel_mapping/common/errors.hpp"

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace mlm::bytes {

class Writer {
 public:
  void u8(std::uint8_t v) { data_.push_back(v); }
  void u32(std::uint32_t v) { little(v, 4); }
  void u64(std::uint64_t v) { little(v, 8); }
  void i32(std::int32_t v) { little(static_cast<std::uint32_t>(v), 4); }
  void f64(double v) {
    std::uint64_t bits = 0;
    std::memcpy(&bits, &v, 8);
    little(bits, 8);
  }
  void raw(const void* p, std::size_t n) {
    const auto* b = static_cast<const std::uint8_t*>(p);
    data_.insert(data_.end(), b, b + n);
  }
  void str(const std::string& s) {
    u32(static_cast<std::uint32_t>(s.size()));
    raw(s.data(), s.size());
  }
  /// What Reader::expectHeader checks: four magic bytes and the format number.
  void header(const char (&magic)[4], std::uint32_t format) {
    raw(magic, 4);
    u32(format);
  }
  const std::vector<std::uint8_t>& data() const { return data_; }
  std::vector<std::uint8_t>& data() { return data_; }

 private:
  void little(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) data_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  std::vector<std::uint8_t> data_;
};

/// Reads from a buffer it does not own; every read past the end throws InputError naming
/// `where` and the offset.
class Reader {
 public:
  Reader(const std::vector<std::uint8_t>& data, std::string where)
      : data_(data.data()), size_(data.size()), where_(std::move(where)) {}
  Reader(const std::uint8_t* data, std::size_t size, std::string where)
      : data_(data), size_(size), where_(std::move(where)) {}

  std::uint8_t u8() { return static_cast<std::uint8_t>(little(1)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(little(4)); }
  std::uint64_t u64() { return little(8); }
  std::int32_t i32() { return static_cast<std::int32_t>(static_cast<std::uint32_t>(little(4))); }
  double f64() {
    const std::uint64_t bits = little(8);
    double v = 0;
    std::memcpy(&v, &bits, 8);
    return v;
  }
  const std::uint8_t* raw(std::uint64_t n) {
    need(n);
    const std::uint8_t* p = data_ + offset_;
    offset_ += n;
    return p;
  }
  std::string str(std::size_t max_size) {
    const std::uint32_t n = u32();
    if (n > max_size) fail("a name of " + std::to_string(n) + " bytes is too long");
    const auto* p = raw(n);
    return std::string(reinterpret_cast<const char*>(p), n);
  }
  void expectMagic(const char (&magic)[4], const std::string& what) {
    need(4);
    if (std::memcmp(data_ + offset_, magic, 4) != 0) fail("not a " + what + " (bad magic)");
    offset_ += 4;
  }
  /// The magic of `what`, then its format, which must be the one this build reads.
  void expectHeader(const char (&magic)[4], std::uint32_t format, const std::string& what) {
    expectMagic(magic, what);
    if (const std::uint32_t found = u32(); found != format) {
      fail(what + " format " + std::to_string(found) + ", this build reads " + std::to_string(format));
    }
  }
  bool atEnd() const { return offset_ == size_; }
  std::size_t offset() const { return offset_; }
  std::size_t left() const { return size_ - offset_; }
  [[noreturn]] void fail(const std::string& problem) const {
    throw InputError(where_ + ": byte " + std::to_string(offset_) + ": " + problem);
  }

 private:
  void need(std::uint64_t n) const {
    if (n > size_ - offset_) {
      fail("truncated: needs " + std::to_string(n) + " more bytes, " +
           std::to_string(size_ - offset_) + " left");
    }
  }
  std::uint64_t little(int n) {
    need(static_cast<std::uint64_t>(n));
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i) v |= static_cast<std::uint64_t>(data_[offset_ + i]) << (8 * i);
    offset_ += static_cast<std::size_t>(n);
    return v;
  }
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t offset_ = 0;
  std::string where_;
};

}  // namespace mlm::bytes
