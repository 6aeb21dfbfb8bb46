#include "multilevel_mapping/ros/input_journal.hpp"

#include "multilevel_mapping/common/byte_io.hpp"
#include "multilevel_mapping/common/errors.hpp"

#include <ros/console.h>

namespace mlm::ros_journal {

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

std::size_t InputJournal::open(const std::string& path, std::string* problem) {
  std::string torn;
  const std::vector<checkpoint::Bytes> records = checkpoint::readJournal(path, &torn);
  std::string skipped;
  std::size_t replayed = 0;
  replaying_ = true;
  for (std::size_t i = 0; i < records.size(); ++i) {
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
    if (records.size() != replayed) {
      *problem += (problem->empty() ? "" : "; ") + std::to_string(records.size() - replayed) +
                  " records skipped, the first: " + skipped;
    }
  }
  journal_ = checkpoint::Journal(path);
  // A torn tail is cut off so that new records follow whole ones.
  if (!torn.empty()) {
    journal_.clear();
    for (const checkpoint::Bytes& record : records) journal_.append(record);
  }
  return replayed;
}

void InputJournal::clear() {
  try {
    journal_.clear();
  } catch (const InputError& e) {
    ROS_ERROR("%s", e.what());
  }
}

}  // namespace mlm::ros_journal
