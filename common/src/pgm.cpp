#include "pgm.hpp"

#include "multilevel_mapping/common/errors.hpp"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>

namespace mlm::detail {
namespace {

constexpr long kMaxSidePixels = 100000;

// Reads the header and pixels of a P5 or P2 file held in `data`; `path` names it in errors.
class PgmParser {
 public:
  PgmParser(const std::string& data, const std::string& path) : data_(data), path_(path) {}

  PgmImage parse() {
    if (data_.size() < 2 || data_[0] != 'P' || (data_[1] != '5' && data_[1] != '2')) {
      fail(describeFormat() + "; only PGM images (P5 or P2) are supported");
    }
    const bool binary = data_[1] == '5';
    pos_ = 2;
    PgmImage image;
    image.width = static_cast<int>(headerNumber("width", 1, kMaxSidePixels));
    image.height = static_cast<int>(headerNumber("height", 1, kMaxSidePixels));
    const long maxval = headerNumber("maxval", 1, 65535);
    if (maxval > 255) fail("maxval " + std::to_string(maxval) + ": only 8-bit PGM is supported");
    const std::uint64_t count =
        static_cast<std::uint64_t>(image.width) * static_cast<std::uint64_t>(image.height);
    image.pixels = binary ? binaryPixels(count) : asciiPixels(count, maxval);
    for (std::uint8_t& pixel : image.pixels) {
      checkPixel(pixel, maxval);
      pixel = static_cast<std::uint8_t>(pixel * 255 / maxval);
    }
    return image;
  }

 private:
  [[noreturn]] void fail(const std::string& problem) const {
    throw InputError(path_ + ": " + problem);
  }

  std::vector<std::uint8_t> binaryPixels(std::uint64_t count) {
    // Exactly one whitespace character separates maxval from the pixel bytes.
    if (pos_ >= data_.size() || !std::isspace(static_cast<unsigned char>(data_[pos_]))) {
      fail("truncated header: no pixel data after maxval");
    }
    ++pos_;
    const std::uint64_t available = data_.size() - pos_;
    if (available < count) {
      fail("truncated pixel data: expected " + std::to_string(count) + " bytes, found " +
           std::to_string(available));
    }
    return std::vector<std::uint8_t>(data_.begin() + static_cast<std::ptrdiff_t>(pos_),
                                     data_.begin() + static_cast<std::ptrdiff_t>(pos_ + count));
  }

  std::vector<std::uint8_t> asciiPixels(std::uint64_t count, long maxval) {
    std::vector<std::uint8_t> pixels;
    // Push one by one: memory grows with the file, not with a header's claimed size.
    for (std::uint64_t i = 0; i < count; ++i) {
      const std::optional<long> value = nextNumber();
      if (!value) {
        fail("truncated or malformed pixel data: " + std::to_string(i) + " of " +
             std::to_string(count) + " values read");
      }
      checkPixel(*value, maxval);
      pixels.push_back(static_cast<std::uint8_t>(*value));
    }
    return pixels;
  }

  void checkPixel(long value, long maxval) const {
    if (value > maxval) {
      fail("pixel value " + std::to_string(value) + " exceeds maxval " + std::to_string(maxval));
    }
  }

  std::string describeFormat() const {
    if (data_.compare(0, 4, "\x89PNG") == 0) return "PNG image";
    if (data_.size() >= 2 && data_[0] == 'P' && (data_[1] == '1' || data_[1] == '3' ||
                                                 data_[1] == '4' || data_[1] == '6')) {
      return std::string("PBM/PPM image (P") + data_[1] + ")";
    }
    return "not a PGM image";
  }

  void skipSpaceAndComments() {
    while (pos_ < data_.size()) {
      if (std::isspace(static_cast<unsigned char>(data_[pos_]))) {
        ++pos_;
      } else if (data_[pos_] == '#') {
        while (pos_ < data_.size() && data_[pos_] != '\n') ++pos_;
      } else {
        break;
      }
    }
  }

  // The next decimal number (saturated at kSaturated); nullopt at the end or on anything else.
  std::optional<long> nextNumber() {
    constexpr long kSaturated = 1000000000;
    skipSpaceAndComments();
    long value = 0;
    const std::size_t start = pos_;
    while (pos_ < data_.size() && std::isdigit(static_cast<unsigned char>(data_[pos_]))) {
      value = std::min(kSaturated, value * 10 + (data_[pos_] - '0'));
      ++pos_;
    }
    if (pos_ == start) return std::nullopt;
    if (pos_ < data_.size() && !std::isspace(static_cast<unsigned char>(data_[pos_])) &&
        data_[pos_] != '#') {
      return std::nullopt;
    }
    return value;
  }

  long headerNumber(const std::string& name, long min, long max) {
    const std::optional<long> value = nextNumber();
    if (!value) fail("missing or malformed " + name + " in the header");
    if (*value < min || *value > max) {
      fail(name + " " + std::to_string(*value) + " is outside " + std::to_string(min) + ".." +
           std::to_string(max));
    }
    return *value;
  }

  const std::string& data_;
  const std::string& path_;
  std::size_t pos_ = 0;
};

}  // namespace

PgmImage readPgm(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) throw InputError(path + ": cannot open the image file");
  const std::string data((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  if (!file && !file.eof()) throw InputError(path + ": cannot read the image file");
  return PgmParser(data, path).parse();
}


}  // namespace mlm::detail
