// What a node needs to resume after a crash: a checkpoint file of named sections, written
// whole or not at all, and an append-only journal of what arrived since the checkpoint.
// ROS-free.
//
// A checkpoint is "MLCK", u32 format, u32 section count, then per section: str name, u64 raw
// size, u32 compressed size, zlib bytes; then a CRC-32 of everything before it. A journal is
// "MLJR", u32 format, then records of u32 size, u32 CRC-32, bytes.
#pragma once

#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

namespace mlm::checkpoint {

using Bytes = std::vector<std::uint8_t>;
using Sections = std::map<std::string, Bytes>;

/// Writes `sections` to `path` through `<path>.tmp`, fsync and a rename: a crash leaves the old
/// checkpoint or the new one. Throws InputError naming the path when it cannot write.
void writeCheckpoint(const std::string& path, const Sections& sections);
/// Reads a checkpoint; throws InputError "<path>: byte N: <problem>" when the file is missing,
/// truncated, corrupt (CRC) or of another format, and bounds every size before allocating.
Sections readCheckpoint(const std::string& path);

/// Append-only records, each flushed to the operating system before append returns (so a
/// crashed process loses none; a lost machine may lose the last ones). Not thread-safe.
class Journal {
 public:
  Journal() = default;
  /// Opens `path` for appending, creating it (and its header) when missing or empty. Throws
  /// InputError naming the path when it cannot.
  explicit Journal(std::string path);
  Journal(Journal&& other) noexcept;
  Journal& operator=(Journal&& other) noexcept;
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;
  ~Journal();

  bool isOpen() const { return file_ != nullptr; }
  const std::string& path() const { return path_; }
  /// Appends one record; throws InputError when the write fails.
  void append(const Bytes& record);
  /// Empties the journal (after a checkpoint took in what it held).
  void clear();

 private:
  void writeHeader();

  std::string path_;
  std::FILE* file_ = nullptr;
};

/// The records of the journal at `path`, oldest first; a missing file has none. Reading stops
/// at a record that is cut short or fails its CRC (a crash while appending): that problem is
/// put in `*problem` (when given) and the records before it are returned. A file that is not a
/// journal throws InputError.
std::vector<Bytes> readJournal(const std::string& path, std::string* problem = nullptr);

}  // namespace mlm::checkpoint
