#include "multilevel_mapping/ros/input_journal.hpp"

#include "multilevel_mapping/common/byte_io.hpp"
#include "multilevel_mapping/common/errors.hpp"

#include <ros/console.h>

namespace mlm::ros_journal {

namespace {
// The first record after clear(): an empty topic (no wrap has one) and the generation.
checkpoint::Bytes generationRecord(std::uint64_t generation) {
  bytes::Writer record;
  record.str("");
  record.u64(generation);
  return record.data();
}

std::optional<std::uint64_t> generationOf(const checkpoint::Bytes& record) {
  if (record.size() != generationRecord(0).size()) return std::nullopt;
  try {
    bytes::Reader in(record.data(), record.size(), "journal record");
    if (!in.str(1024).empty()) return std::nullopt;
    return in.u64();
  } catch (const InputError&) {
    return std::nullopt;
  }
}
}  // namespace

void InputJournal::append(const std::string& topic, const std::vector<std::uint8_t>& bytes) {
  bytes::Writer record;
  record.str(topic);
  record.raw(bytes.data(), bytes.size());
  try {
    journal_.append(record.data());
  } catch (const InputError& e) {
    // Taken in anyway: it is here now, and only a crash before the next checkpoint loses it.
    ++failures_;
    ROS_ERROR_THROTTLE(10.0, "%s (%llu messages not journaled)", e.what(),
                       static_cast<unsigned long long>(failures_));
  }
}

std::size_t InputJournal::open(const std::string& path, std::string* problem,
                               std::optional<std::uint64_t> generation) {
  std::string torn;
  const std::vector<checkpoint::Bytes> records = checkpoint::readJournal(path, &torn);
  const std::optional<std::uint64_t> journal_generation =
      records.empty() ? std::nullopt : generationOf(records.front());
  const std::size_t first = journal_generation ? 1 : 0;
  const std::uint64_t journal_of = journal_generation.value_or(0);
  const std::uint64_t resumed = generation.value_or(0);
  const bool stale = generation && journal_generation && journal_of != resumed;
  std::string skipped;
  std::size_t replayed = 0;
  replaying_ = true;
  for (std::size_t i = stale ? records.size() : first; i < records.size(); ++i) {
    const std::string where = path + ": record " + std::to_string(i + 1);
    try {
      bytes::Reader in(records[i].data(), records[i].size(), where);
      const std::string topic = in.str(1024);
      const auto replayer = replayers_.find(topic);
      if (replayer == replayers_.end()) throw InputError(where + ": topic " + topic + " is not taken in");
      const std::size_t size = in.left();
      replayer->second(in.raw(size), size, where);
      ++replayed;
    } catch (const InputError& e) {
      if (skipped.empty()) skipped = e.what();
    }
  }
  replaying_ = false;
  if (problem) {
    problem->clear();
    if (!torn.empty()) *problem = torn + ": dropped, the node died while writing it";
    if (stale) {
      *problem += (problem->empty() ? "" : "; ") + path + " follows checkpoint " +
                  std::to_string(journal_of) + ", not the one resumed (" + std::to_string(resumed) +
                  "), which holds what it had: not replayed";
    } else if (records.size() - first != replayed) {
      *problem += (problem->empty() ? "" : "; ") + std::to_string(records.size() - first - replayed) +
                  " records skipped, the first: " + skipped;
    }
  }
  journal_ = checkpoint::Journal(path);
  if (stale) {
    // What follows belongs to the checkpoint resumed.
    journal_.clear();
    journal_.append(generationRecord(resumed));
  } else if (!torn.empty()) {
    // A torn tail is cut off so that new records follow whole ones.
    journal_.clear();
    for (const checkpoint::Bytes& record : records) journal_.append(record);
  }
  return replayed;
}

void InputJournal::clear(std::uint64_t generation) {
  try {
    journal_.clear();
    journal_.append(generationRecord(generation));
  } catch (const InputError& e) {
    ROS_ERROR("%s", e.what());
  }
}

}  // namespace mlm::ros_journal
