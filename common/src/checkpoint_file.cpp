#include "multilevel_mapping/common/checkpoint_file.hpp"

#include "multilevel_mapping/common/byte_io.hpp"
#include "multilevel_mapping/common/errors.hpp"

#include <fcntl.h>
#include <unistd.h>
#include <zlib.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <utility>

namespace mlm::checkpoint {

namespace fs = std::filesystem;

namespace {

constexpr char kCheckpointMagic[4] = {'M', 'L', 'C', 'K'};
constexpr char kJournalMagic[4] = {'M', 'L', 'J', 'R'};
constexpr std::uint32_t kFormat = 2;  // 2: each section says whether it is compressed
constexpr std::uint8_t kStored = 0;
constexpr std::uint8_t kZlib = 1;
// Larger sections are stored as they are: zlib (even at level 1, ~150 MB/s here) took most of
// the leader's 0.5 s checkpoints of some 50 MB, which write and fsync in 0.07 s.
constexpr std::size_t kCompressBelowBytes = 1u << 20;
constexpr std::size_t kMaxSections = 4096;
constexpr std::size_t kMaxName = 256;
constexpr std::uint64_t kMaxSectionBytes = 4ull << 30;  // 4 GiB raw per section
constexpr std::uint32_t kMaxRecordBytes = 256u << 20;   // 256 MiB per journal record

std::uint32_t crcOf(const std::uint8_t* data, std::size_t size) {
  return static_cast<std::uint32_t>(crc32(0L, data, static_cast<uInt>(size)));
}

Bytes readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot be read");
  return Bytes(std::istreambuf_iterator<char>(in), {});
}

void writeAll(int fd, const Bytes& bytes, const std::string& path) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw InputError(path + ": cannot write the checkpoint: " + std::strerror(errno));
    done += static_cast<std::size_t>(n);
  }
}

}  // namespace

void writeCheckpoint(const std::string& path, const Sections& sections) {
  bytes::Writer out;
  out.header(kCheckpointMagic, kFormat);
  out.u32(static_cast<std::uint32_t>(sections.size()));
  for (const auto& [name, raw] : sections) {
    out.str(name);
    out.u64(raw.size());
    if (raw.size() >= kCompressBelowBytes) {
      out.u8(kStored);
      out.raw(raw.data(), raw.size());
      continue;
    }
    uLongf packed_size = compressBound(static_cast<uLong>(raw.size()));
    Bytes packed(packed_size);
    if (compress2(packed.data(), &packed_size, raw.data(), static_cast<uLong>(raw.size()), 1) != Z_OK) {
      throw InputError(path + ": section " + name + " cannot be compressed");
    }
    out.u8(kZlib);
    out.u32(static_cast<std::uint32_t>(packed_size));
    out.raw(packed.data(), packed_size);
  }
  out.u32(crcOf(out.data().data(), out.data().size()));

  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw InputError(tmp + ": cannot write the checkpoint: " + std::strerror(errno));
  try {
    writeAll(fd, out.data(), tmp);
    if (::fsync(fd) != 0) throw InputError(tmp + ": cannot write the checkpoint: " + std::strerror(errno));
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
  std::error_code error;
  fs::rename(tmp, path, error);
  if (error) throw InputError(path + ": cannot write the checkpoint: " + error.message());
}

Sections readCheckpoint(const std::string& path) {
  const Bytes data = readFile(path);
  bytes::Reader in(data, path);
  in.expectHeader(kCheckpointMagic, kFormat, "checkpoint");
  if (data.size() < 4 || crcOf(data.data(), data.size() - 4) !=
                             bytes::Reader(data.data() + data.size() - 4, 4, path).u32()) {
    in.fail("CRC mismatch: the checkpoint is corrupt or cut short");
  }
  const std::uint32_t count = in.u32();
  if (count > kMaxSections) in.fail(std::to_string(count) + " sections are too many");
  Sections sections;
  for (std::uint32_t i = 0; i < count; ++i) {
    std::string name = in.str(kMaxName);
    const std::uint64_t raw_size = in.u64();
    if (raw_size > kMaxSectionBytes) in.fail("section " + name + " is too large");
    const std::uint8_t encoding = in.u8();
    Bytes raw;
    if (encoding == kStored) {
      const std::uint8_t* stored = in.raw(raw_size);
      raw.assign(stored, stored + raw_size);
    } else if (encoding == kZlib) {
      const std::uint32_t packed_size = in.u32();
      const std::uint8_t* packed = in.raw(packed_size);
      raw.resize(static_cast<std::size_t>(raw_size));
      uLongf out_size = static_cast<uLongf>(raw_size);
      if (uncompress(raw.data(), &out_size, packed, packed_size) != Z_OK || out_size != raw_size) {
        in.fail("section " + name + " does not decompress to its size");
      }
    } else {
      in.fail("section " + name + " has an unknown encoding " + std::to_string(encoding));
    }
    if (!sections.emplace(std::move(name), std::move(raw)).second) in.fail("a section twice");
  }
  in.u32();  // the CRC, checked above
  if (!in.atEnd()) in.fail("bytes after the CRC");
  return sections;
}

Journal::Journal(std::string path) : path_(std::move(path)) {
  file_ = std::fopen(path_.c_str(), "ab");
  if (file_ == nullptr) {
    throw InputError(path_ + ": cannot open the journal: " + std::strerror(errno));
  }
  std::fseek(file_, 0, SEEK_END);
  if (std::ftell(file_) == 0) writeHeader();
}

Journal::Journal(Journal&& other) noexcept
    : path_(std::move(other.path_)), file_(std::exchange(other.file_, nullptr)) {}

Journal& Journal::operator=(Journal&& other) noexcept {
  if (this != &other) {
    if (file_ != nullptr) std::fclose(file_);
    path_ = std::move(other.path_);
    file_ = std::exchange(other.file_, nullptr);
  }
  return *this;
}

Journal::~Journal() {
  if (file_ != nullptr) std::fclose(file_);
}

void Journal::writeHeader() {
  bytes::Writer header;
  header.raw(kJournalMagic, 4);
  header.u32(kFormat);
  if (std::fwrite(header.data().data(), 1, header.data().size(), file_) != header.data().size() ||
      std::fflush(file_) != 0) {
    throw InputError(path_ + ": cannot write the journal: " + std::strerror(errno));
  }
}

void Journal::append(const Bytes& record) {
  if (file_ == nullptr) throw InputError("journal: not open");
  if (record.size() > kMaxRecordBytes) {
    throw InputError(path_ + ": a journal record of " + std::to_string(record.size()) +
                     " bytes is too large");
  }
  bytes::Writer head;
  head.u32(static_cast<std::uint32_t>(record.size()));
  head.u32(crcOf(record.data(), record.size()));
  if (std::fwrite(head.data().data(), 1, head.data().size(), file_) != head.data().size() ||
      std::fwrite(record.data(), 1, record.size(), file_) != record.size() ||
      std::fflush(file_) != 0) {
    throw InputError(path_ + ": cannot write the journal: " + std::strerror(errno));
  }
}

void Journal::clear() {
  if (file_ == nullptr) return;
  std::FILE* reopened = std::freopen(path_.c_str(), "wb", file_);
  file_ = reopened;
  if (file_ == nullptr) throw InputError(path_ + ": cannot empty the journal: " + std::strerror(errno));
  writeHeader();
}

std::vector<Bytes> readJournal(const std::string& path, std::string* problem) {
  std::vector<Bytes> records;
  std::error_code error;
  if (!fs::exists(path, error)) return records;
  const Bytes data = readFile(path);
  if (data.empty()) return records;
  bytes::Reader in(data, path);
  in.expectHeader(kJournalMagic, kFormat, "journal");
  while (!in.atEnd()) {
    const std::size_t at = in.offset();
    const std::size_t left = data.size() - at;
    if (left < 8) {
      if (problem) *problem = path + ": byte " + std::to_string(at) + ": a record cut short";
      break;
    }
    const std::uint32_t size = in.u32();
    const std::uint32_t crc = in.u32();
    if (size > left - 8) {
      if (problem) *problem = path + ": byte " + std::to_string(at) + ": a record cut short";
      break;
    }
    const std::uint8_t* p = in.raw(size);
    if (crcOf(p, size) != crc) {
      if (problem) *problem = path + ": byte " + std::to_string(at) + ": a record fails its CRC";
      break;
    }
    records.emplace_back(p, p + size);
  }
  return records;
}

}  // namespace mlm::checkpoint
