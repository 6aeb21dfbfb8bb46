#include "multilevel_mapping/ros/node_checkpoint.hpp"

#include "multilevel_mapping/common/errors.hpp"

#include <ros/console.h>
#include <ros/param.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <memory>

namespace mlm::ros_checkpoint {

namespace fs = std::filesystem;

namespace {
constexpr char kJournalFile[] = "inputs.journal";
constexpr char kRunSection[] = "run";
constexpr char kGenerationSection[] = "generation";
}  // namespace

std::string runId() {
  std::string run_id;
  ros::param::get("/run_id", run_id);
  return run_id;
}

void writeTime(bytes::Writer& out, const ros::Time& t) {
  out.u32(t.sec);
  out.u32(t.nsec);
}

ros::Time readTime(bytes::Reader& in) {
  const std::uint32_t sec = in.u32();
  const std::uint32_t nsec = in.u32();
  if (nsec >= 1000000000u) in.fail("a time with nsec >= 1e9");
  return ros::Time(sec, nsec);
}

void writeOptionalTime(bytes::Writer& out, const std::optional<ros::Time>& t) {
  out.u8(t.has_value());
  writeTime(out, t.value_or(ros::Time()));
}

std::optional<ros::Time> readOptionalTime(bytes::Reader& in) {
  const bool has = in.u8() != 0;
  const ros::Time t = readTime(in);
  return has ? std::optional<ros::Time>(t) : std::nullopt;
}

std::string NodeCheckpoint::path() const { return (fs::path(config_.dir) / file_).string(); }

void NodeCheckpoint::moveAside(const std::string& why) const {
  std::error_code error;
  fs::rename(path(), path() + ".old", error);
  ROS_WARN("%s: %s not resumed (%s): moved to %s.old; the run starts empty", node_.c_str(),
           path().c_str(), why.c_str(), path().c_str());
}

bool NodeCheckpoint::load(
    const std::function<void(const checkpoint::Sections&, const std::string& where)>& apply) {
  std::error_code error;
  fs::create_directories(config_.dir, error);
  if (error) {
    throw InputError("checkpoint/dir: " + config_.dir + ": cannot create the folder: " + error.message());
  }
  bool resumed = false;
  if (fs::exists(path(), error)) {
    const auto modified = fs::last_write_time(path(), error);
    const double age_s =
        error ? 0.0 : std::chrono::duration<double>(fs::file_time_type::clock::now() - modified).count();
    if (!config_.resume) {
      moveAside("checkpoint/resume is false");
    } else if (age_s > config_.max_age_s) {
      moveAside("it is " + std::to_string(static_cast<long>(age_s)) + " s old, more than checkpoint/max_age_s");
    } else {
      try {
        const checkpoint::Sections sections = checkpoint::readCheckpoint(path());
        const auto run = sections.find(kRunSection);
        const std::string saved_run =
            run == sections.end() ? "" : std::string(run->second.begin(), run->second.end());
        if (saved_run != runId()) {
          moveAside("it is of another run: /run_id " + saved_run + ", now " + runId());
        } else {
          std::uint64_t generation = 0;
          if (const auto it = sections.find(kGenerationSection); it != sections.end()) {
            bytes::Reader in(it->second, path() + " [generation]");
            generation = in.u64();
          }
          apply(sections, path());
          generation_ = generation;
          resumed = true;
        }
      } catch (const InputError& e) {
        ROS_ERROR("%s: checkpoint unusable: %s", node_.c_str(), e.what());
        moveAside("unusable");
      }
    }
  }
  if (!resumed) {
    fs::remove(fs::path(config_.dir) / kJournalFile, error);  // it went with that checkpoint
    // The companion belongs to the map not resumed: a link queue's packets must not reach this
    // run's base station.
    if (!companion_.empty() && fs::exists(companion_, error)) {
      fs::remove_all(companion_ + ".old", error);
      fs::rename(companion_, companion_ + ".old", error);
      ROS_WARN("%s: %s moved to %s.old with the checkpoint not resumed", node_.c_str(),
               companion_.c_str(), companion_.c_str());
    }
  }
  return resumed;
}

bytes::Reader NodeCheckpoint::section(const checkpoint::Sections& sections, const std::string& name,
                                      const std::string& where) {
  const auto it = sections.find(name);
  if (it == sections.end()) throw InputError(where + ": no " + name + " section");
  return bytes::Reader(it->second, where + " [" + name + "]");
}

void NodeCheckpoint::loadPart(const checkpoint::Sections& sections, const std::string& name,
                              const std::function<void(bytes::Reader&)>& apply) const {
  const auto section = sections.find(name);
  if (section == sections.end()) {
    ROS_WARN("%s: %s has no %s: it starts fresh", node_.c_str(), path().c_str(), name.c_str());
    return;
  }
  try {
    bytes::Reader in(section->second, path() + " [" + name + "]");
    apply(in);
  } catch (const InputError& e) {
    ROS_ERROR("%s: %s: it starts fresh", node_.c_str(), e.what());
  }
}

std::size_t NodeCheckpoint::replayJournal() {
  const fs::path journal = fs::path(config_.dir) / kJournalFile;
  try {
    std::string problem;
    const std::size_t replayed = journal_.open(journal.string(), &problem, generation_);
    if (!problem.empty()) ROS_WARN("%s: %s", node_.c_str(), problem.c_str());
    return replayed;
  } catch (const InputError& e) {
    ROS_ERROR("%s: %s: what came since the checkpoint is not replayed (moved to %s.bad)",
              node_.c_str(), e.what(), journal.c_str());
    std::error_code error;
    fs::rename(journal, journal.string() + ".bad", error);
    journal_.open(journal.string(), nullptr);  // InputError: the folder is unusable, fatal
    return 0;
  }
}

void NodeCheckpoint::addPart(checkpoint::Sections& sections, const std::string& name,
                             const std::function<void(bytes::Writer&)>& save) {
  bytes::Writer out;
  save(out);
  sections[name] = std::move(out.data());
}

std::optional<double> NodeCheckpoint::write(checkpoint::Sections sections,
                                            std::chrono::steady_clock::time_point started) {
  const std::string run_id = runId();
  sections[kRunSection] = checkpoint::Bytes(run_id.begin(), run_id.end());
  const std::uint64_t generation = generation_ + 1;
  addPart(sections, kGenerationSection, [generation](bytes::Writer& out) { out.u64(generation); });
  std::error_code error;
  fs::create_directories(config_.dir, error);  // again, should someone have removed it
  try {
    checkpoint::writeCheckpoint(path(), sections);
  } catch (const InputError& e) {
    ROS_ERROR_THROTTLE(30.0, "%s: %s; the journal keeps what came since the last checkpoint",
                       node_.c_str(), e.what());
    return std::nullopt;
  }
  // A crash here leaves the new checkpoint with the journal of the one before: the generation
  // at its start tells the restarted node not to replay it.
  generation_ = generation;
  journal_.clear(generation);
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started).count();
}

void NodeCheckpoint::remove(bool keep_companion) {
  if (!enabled()) return;
  std::error_code error;
  if (!companion_.empty() && companion_owned_ && !keep_companion) fs::remove_all(companion_, error);
  fs::remove(path(), error);
  fs::remove(fs::path(config_.dir) / kJournalFile, error);
  fs::remove(config_.dir, error);  // when empty
}

ros::WallTimer reacknowledgeWhenConnected(ros::NodeHandle& nh, std::function<bool()> connected,
                                          std::function<void()> reacknowledge, double wait_s) {
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(wait_s);
  auto done = std::make_shared<bool>(false);
  return nh.createWallTimer(
      ros::WallDuration(0.02),
      [connected = std::move(connected), reacknowledge = std::move(reacknowledge), deadline, done](
          const ros::WallTimerEvent&) {
        if (*done || (!connected() && ros::WallTime::now() < deadline)) return;
        *done = true;
        reacknowledge();
      });
}

ros::WallTimer resumeRobot(ros::NodeHandle& nh, NodeCheckpoint& checkpoint, bool resumed,
                           const std::string& robot, const ros::Time& last_stamp,
                           const std::optional<ros::Time>& last_ack, link_ros::LinkSender* link,
                           std::vector<ros::Subscriber> inputs, ros::Publisher done,
                           const std::function<void()>& write,
                           std::function<void(const ros::Time&)> publish_done) {
  const std::size_t replayed = checkpoint.replayJournal();
  if (link) link->endReplay();
  if (resumed) {
    ROS_INFO("[%s] resumed from %s (sim time %.1f s) and %zu messages journaled since",
             robot.c_str(), checkpoint.path().c_str(), last_stamp.toSec(), replayed);
  }
  write();  // the starting point; empties the journal
  if (!resumed || !last_ack) return {};
  return reacknowledgeWhenConnected(
      nh,
      [inputs = std::move(inputs), done, link] {
        return done.getNumSubscribers() > 0 &&
               std::all_of(inputs.begin(), inputs.end(),
                           [](const ros::Subscriber& input) { return input.getNumPublishers() > 0; }) &&
               (!link || link->connected());
      },
      [&last_ack, link, publish_done = std::move(publish_done)] {
        if (link) link->sendFrame(*last_ack, false);
        publish_done(*last_ack);
      });
}

}  // namespace mlm::ros_checkpoint
