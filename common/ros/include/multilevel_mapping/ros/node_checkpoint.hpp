// A node's checkpoint and input journal on disk, as the base station and the follower keep
// them: <dir>/<file> holds the node's state (named sections) as of its last checkpoint,
// <dir>/inputs.journal every message taken in since (see InputJournal). A node restarted on
// the same ROS master (roslaunch's respawn) loads the first and replays the second; one of
// another launch (another /run_id), too old, unreadable or told not to resume moves them aside
// and starts empty.
#pragma once

#include "multilevel_mapping/common/byte_io.hpp"
#include "multilevel_mapping/common/checkpoint_config.hpp"
#include "multilevel_mapping/common/checkpoint_file.hpp"
#include "multilevel_mapping/ros/input_journal.hpp"
#include "multilevel_mapping/ros/link_ros.hpp"

#include <ros/node_handle.h>
#include <ros/time.h>
#include <ros/wall_timer.h>

#include <chrono>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace mlm::ros_checkpoint {

class NodeCheckpoint {
 public:
  /// `file` is the checkpoint's name in the folder. Off until configure() gives it a folder;
  /// `node` names the log lines.
  explicit NodeCheckpoint(std::string file) : file_(std::move(file)) {}
  void configure(std::string node, checkpoint::CheckpointConfig config) {
    node_ = std::move(node);
    config_ = std::move(config);
  }

  bool enabled() const { return !config_.dir.empty(); }
  /// A folder that belongs with the checkpoint's map (a robot's link queue): moved to
  /// <folder>.old, with a warning, when load() does not resume. `owned` (one the node made in
  /// the checkpoint folder, not one it was given) is removed too by remove().
  void setCompanion(std::string folder, bool owned) {
    companion_ = std::move(folder);
    companion_owned_ = owned;
  }
  const checkpoint::CheckpointConfig& config() const { return config_; }
  std::string path() const;
  /// What the node's subscriptions go through (see InputJournal::wrap).
  ros_journal::InputJournal& journal() { return journal_; }
  bool replaying() const { return journal_.replaying(); }

  /// Makes the folder (InputError when it cannot: fatal, checkpoints were asked for), then reads
  /// the checkpoint if it is to be resumed and hands its sections to `apply`. An InputError from
  /// `apply` (which must then have changed nothing) makes the checkpoint unusable. Returns
  /// whether it was resumed; when not, the checkpoint is moved to <file>.old (with a warning
  /// saying why) and the journal that went with it is removed.
  bool load(const std::function<void(const checkpoint::Sections&, const std::string& where)>& apply);
  /// A reader of section `name`; InputError when there is none (`where` names the checkpoint).
  static bytes::Reader section(const checkpoint::Sections& sections, const std::string& name,
                               const std::string& where);
  /// Runs `apply` on section `name` of `sections`; a missing or bad section is logged and
  /// skipped (that part of the node starts fresh, the others resume).
  void loadPart(const checkpoint::Sections& sections, const std::string& name,
                const std::function<void(bytes::Reader&)>& apply) const;
  /// Replays the journal through the wrapped handlers, then journals what comes next. Returns
  /// how many messages were replayed. A journal that cannot be read is moved to .bad (logged).
  std::size_t replayJournal();

  /// Adds section `name` written by `save`.
  static void addPart(checkpoint::Sections& sections, const std::string& name,
                      const std::function<void(bytes::Writer&)>& save);
  /// Writes `sections` (with the run's id) and empties the journal. Returns the milliseconds
  /// since `started` (the node's serialisation of its state, when it started the clock before
  /// that), or nothing when it could not write (logged; the journal keeps what came since the
  /// last one).
  std::optional<double> write(checkpoint::Sections sections,
                              std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now());
  /// The run is over: the checkpoint and journal go, an owned companion folder too unless
  /// `keep_companion`, and the folder when that leaves it empty.
  void remove(bool keep_companion = false);

 private:
  void moveAside(const std::string& why) const;

  std::string node_;
  checkpoint::CheckpointConfig config_;
  std::string file_;
  std::string companion_;
  bool companion_owned_ = false;
  ros_journal::InputJournal journal_;
  /// Of the checkpoint last written or resumed; the journal starts with it (see InputJournal).
  std::uint64_t generation_ = 0;
};

/// Subscribes `handle` of `node` to `topic` through the checkpoint's journal (see
/// InputJournal::wrap): a restarted node replays what came after its checkpoint.
template <typename Message, typename Node>
ros::Subscriber subscribeJournaled(ros::NodeHandle& nh, NodeCheckpoint& checkpoint,
                                   const std::string& topic, std::uint32_t queue, Node* node,
                                   void (Node::*handle)(const boost::shared_ptr<const Message>&)) {
  return nh.subscribe<Message>(
      topic, queue,
      checkpoint.journal().wrap<Message>(
          topic, [node, handle](const boost::shared_ptr<const Message>& msg) { (node->*handle)(msg); }));
}

/// After a resume, a simulator in lockstep may wait for a frame the node never got. Told which
/// frame was done last, it sends that frame again rather than waiting out its timeout: the
/// timer calls `reacknowledge` once, when `connected` holds (every input and the
/// acknowledgement topic connected again) or after `wait_s` of wall time.
ros::WallTimer reacknowledgeWhenConnected(ros::NodeHandle& nh, std::function<bool()> connected,
                                          std::function<void()> reacknowledge, double wait_s = 5.0);

/// What a robot's node does once it loaded its checkpoint (or found none): replays the journal,
/// ends the link's replay, says so in the log and writes the starting checkpoint (`write`,
/// which empties the journal). When it resumed and had acknowledged a frame (`last_ack`, read
/// when the timer fires), it tells the simulator again once `done` has a subscriber, every one
/// of `inputs` a publisher and the link is connected (reacknowledgeWhenConnected): the link
/// sends that frame (without waiting for its downlink) and `publish_done` acknowledges it.
/// Returns that timer, which the node must keep.
ros::WallTimer resumeRobot(ros::NodeHandle& nh, NodeCheckpoint& checkpoint, bool resumed,
                           const std::string& robot, const ros::Time& last_stamp,
                           const std::optional<ros::Time>& last_ack, link_ros::LinkSender* link,
                           std::vector<ros::Subscriber> inputs, ros::Publisher done,
                           const std::function<void()>& write,
                           std::function<void(const ros::Time&)> publish_done);

/// The ROS master's run (roslaunch sets /run_id when it starts the master): a respawned node,
/// or one restarted on its own against the same master, has the same; a new launch of the whole
/// system has another, and must not resume the last run's checkpoint.
std::string runId();

/// ROS times in the checkpoints' byte format; readTime fails on a time that is none.
void writeTime(bytes::Writer& out, const ros::Time& t);
ros::Time readTime(bytes::Reader& in);
void writeOptionalTime(bytes::Writer& out, const std::optional<ros::Time>& t);
std::optional<ros::Time> readOptionalTime(bytes::Reader& in);

}  // namespace mlm::ros_checkpoint
