// Checkpoint files and journals: round trips, and every way a crash or a bad disk can leave them
// (cut short, corrupt, another format), which must read as a clear InputError or, for a
// journal's torn tail, as the records before it.
#include "multilevel_mapping/common/checkpoint_file.hpp"

#include "test_helpers.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>

namespace {

namespace fs = std::filesystem;
using mlm::checkpoint::Bytes;
using mlm::checkpoint::Journal;
using mlm::checkpoint::readCheckpoint;
using mlm::checkpoint::readJournal;
using mlm::checkpoint::Sections;
using mlm::checkpoint::writeCheckpoint;
using mlm::test::has;
using mlm::test::inputErrorOf;

fs::path freshDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                       ("mlm_checkpoint_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

Bytes readAll(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), {});
}

void writeAll(const fs::path& path, const Bytes& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

Sections someSections() {
  Sections sections;
  sections["station"] = Bytes(100000, 7);  // compresses well
  Bytes noisy;
  for (int i = 0; i < 5000; ++i) noisy.push_back(static_cast<std::uint8_t>((i * 2654435761u) >> 13));
  sections["localizer/follower"] = noisy;
  sections["empty"] = {};
  return sections;
}

TEST(Checkpoint, RoundTripsItsSectionsAndLeavesNoTemporaryFile) {
  const fs::path dir = freshDir("round_trip");
  const std::string path = (dir / "base_station.ckpt").string();
  writeCheckpoint(path, someSections());
  EXPECT_EQ(readCheckpoint(path), someSections());
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  EXPECT_LT(fs::file_size(path), 20000u);  // compressed
  // A second checkpoint replaces the first.
  writeCheckpoint(path, {{"station", {1, 2, 3}}});
  EXPECT_EQ(readCheckpoint(path), (Sections{{"station", {1, 2, 3}}}));
}

TEST(Checkpoint, EveryCutAndEveryFlippedByteIsAnInputError) {
  const fs::path dir = freshDir("corrupt");
  const std::string path = (dir / "a.ckpt").string();
  writeCheckpoint(path, someSections());
  const Bytes whole = readAll(path);
  const std::string cut_path = (dir / "cut.ckpt").string();
  for (std::size_t size = 0; size < whole.size(); size += 97) {
    writeAll(cut_path, Bytes(whole.begin(), whole.begin() + static_cast<std::ptrdiff_t>(size)));
    EXPECT_TRUE(has(inputErrorOf([&] { readCheckpoint(cut_path); }), cut_path)) << size;
  }
  for (std::size_t at = 0; at < whole.size(); at += 101) {
    Bytes flipped = whole;
    flipped[at] ^= 0x20;
    writeAll(cut_path, flipped);
    EXPECT_FALSE(inputErrorOf([&] { readCheckpoint(cut_path); }).empty()) << at;
  }
  EXPECT_TRUE(has(inputErrorOf([&] { readCheckpoint((dir / "missing.ckpt").string()); }),
                  "cannot be read"));
  writeAll(cut_path, {'M', 'L', 'P', 'K', 1, 0, 0, 0});
  EXPECT_TRUE(has(inputErrorOf([&] { readCheckpoint(cut_path); }), "bad magic"));
}

TEST(Checkpoint, AnUnwritableFolderIsAnInputErrorThatNamesIt) {
  const std::string path = "/proc/mlm_no_such_place/base_station.ckpt";
  EXPECT_TRUE(has(inputErrorOf([&] { writeCheckpoint(path, someSections()); }), path));
}

TEST(Journal, KeepsRecordsAcrossReopeningAndClears) {
  const fs::path dir = freshDir("journal");
  const std::string path = (dir / "link.journal").string();
  EXPECT_TRUE(readJournal(path).empty());  // missing: no records
  {
    Journal journal(path);
    journal.append({1, 2, 3});
    journal.append({});
  }
  {
    Journal journal(path);  // appends after what is there
    journal.append({9});
  }
  EXPECT_EQ(readJournal(path), (std::vector<Bytes>{{1, 2, 3}, {}, {9}}));
  Journal journal(path);
  journal.clear();
  EXPECT_TRUE(readJournal(path).empty());
  journal.append({4});
  EXPECT_EQ(readJournal(path), (std::vector<Bytes>{{4}}));
}

TEST(Journal, ATornTailGivesTheRecordsBeforeItAndSaysWhere) {
  const fs::path dir = freshDir("torn");
  const std::string path = (dir / "link.journal").string();
  {
    Journal journal(path);
    journal.append(Bytes(50, 1));
    journal.append(Bytes(50, 2));
  }
  const Bytes whole = readAll(path);
  for (std::size_t cut = 1; cut < 58; ++cut) {  // into the second record
    writeAll(path, Bytes(whole.begin(), whole.end() - static_cast<std::ptrdiff_t>(cut)));
    std::string problem;
    EXPECT_EQ(readJournal(path, &problem), (std::vector<Bytes>{Bytes(50, 1)})) << cut;
    EXPECT_TRUE(has(problem, "cut short")) << problem;
  }
  Bytes flipped = whole;
  flipped.back() ^= 1;
  writeAll(path, flipped);
  std::string problem;
  EXPECT_EQ(readJournal(path, &problem).size(), 1u);
  EXPECT_TRUE(has(problem, "CRC")) << problem;
  writeAll(path, {'n', 'o', 'p', 'e', 0, 0, 0, 0});
  EXPECT_TRUE(has(inputErrorOf([&] { readJournal(path); }), "not a journal"));
}

}  // namespace
