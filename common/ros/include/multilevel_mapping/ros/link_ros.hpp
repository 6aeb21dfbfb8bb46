// The robot -> base station link on ROS topics: a robot's LinkSender queues its grids (as
// increments) and poses and puts what is due on /<robot>/link/uplink once per frame; the base
// station's LinkReceiver takes them in order, without duplicates, hands out LevelGrid and
// PoseStamped messages as if they had come directly, and acknowledges. The protocol itself is
// mlm_link (ROS-free); this file only converts and wires.
#pragma once

#include "multilevel_mapping/common/grid_delta.hpp"
#include "multilevel_mapping/common/link_config.hpp"
#include "multilevel_mapping/common/store_forward.hpp"
#include "multilevel_mapping/ros/input_journal.hpp"

#include <geometry_msgs/PoseStamped.h>
#include <multilevel_mapping/LevelGrid.h>
#include <multilevel_mapping/LinkAck.h>
#include <multilevel_mapping/LinkUplink.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>

namespace mlm::link_ros {

namespace topics {
constexpr char kUplink[] = "link/uplink";      // robot -> (relay) -> base station, in the robot's ns
constexpr char kDownlink[] = "link/downlink";  // acknowledgements back, in the robot's ns
}  // namespace topics

using link::LinkSenderConfig;

class LinkSender {
 public:
  /// `nh` is the robot's namespace. Throws InputError when the queue folder cannot be used.
  LinkSender(ros::NodeHandle nh, std::string robot, LinkSenderConfig config);

  /// Queues a grid: an increment on the last one queued for its level, or whole.
  void queueGrid(const multilevel_mapping::LevelGrid& msg);
  void queuePose(const geometry_msgs::PoseStamped& msg);
  /// Counts a raw sensor message for the report's comparison.
  void countRawSensorBytes(std::uint64_t bytes) { raw_sensor_bytes_ += bytes; }
  /// Once per frame: takes the acknowledgements in, puts what is due on the uplink, stamped
  /// with the frame (whose stamp is also the resend clock). `wait_for_downlink: false` skips
  /// the config's wait for the frame's acknowledgements (a restarted robot telling the relay
  /// which frame it did last: that frame's downlink went out while it was dead).
  void sendFrame(const ros::Time& frame_stamp, bool wait_for_downlink = true);
  /// The run is over (the simulator says done): no frames will come, so from now on a wall
  /// timer keeps sending what is due until the queue is empty. Without it the timer starts
  /// after 5 s without a frame (a scanner that stopped).
  void setRunDone() { run_done_ = true; }

  const link::OutboundQueue& queue() const { return queue_; }
  /// At the end of a run: whether packets never reached the base station (a warning then says
  /// how many and where they stay).
  bool reportUnsent() const;
  /// The uplink has a subscriber and the downlink a publisher (a relay or the base station).
  bool connected() const { return uplink_pub_.getNumSubscribers() > 0 && downlink_sub_.getNumPublishers() > 0; }

  /// For the robot's checkpoint: the last grid queued per level (the base of the next
  /// increment), the seq the queue hands out next, the counts.
  void saveState(bytes::Writer& out) const;
  /// Restores saveState's bytes; throws InputError and changes nothing when they are bad. What
  /// was queued between that checkpoint and a crash is on disk in the queue already: while the
  /// robot replays its journal, each packet it queues again is known by its seq and not queued
  /// twice, until the queue's seqs are caught up with or endReplay() is called.
  void loadState(bytes::Reader& in);
  /// The journal is replayed. Fewer packets than were queued before the crash (the journal
  /// lost some): the next grids go whole, since increments on a base the receiver may not
  /// hold would not apply.
  void endReplay();

 private:
  /// During a replay, the seq of a packet that was queued before the crash; nothing otherwise.
  std::optional<std::uint64_t> takeReplayedSeq();
  void takeAcks(double clock_s);
  void publish(const ros::Time& stamp, double clock_s);
  void onIdleTimer();
  void warnIfNotPersisted();

  ros::NodeHandle nh_;
  std::string robot_;
  LinkSenderConfig config_;
  link::OutboundQueue queue_;
  ros::CallbackQueue downlink_queue_;
  ros::Subscriber downlink_sub_;
  ros::Publisher uplink_pub_;
  std::vector<multilevel_mapping::LinkAck> acks_;  ///< received, not yet applied
  ros::Time last_downlink_stamp_;
  ros::Time last_frame_stamp_;
  std::optional<ros::WallTime> last_frame_wall_;
  bool run_done_ = false;
  std::optional<double> last_ack_progress_s_;  ///< resend clock when an ack last removed packets
  std::optional<std::uint32_t> last_published_queued_;
  ros::WallTimer idle_timer_;
  struct LevelState {
    link::GridImage grid;  ///< last queued
    std::uint64_t seq = 0;
  };
  std::map<LevelId, LevelState> levels_;
  std::uint64_t raw_sensor_bytes_ = 0;
  std::uint64_t reported_not_persisted_ = 0;
  std::optional<std::uint64_t> replay_seq_;  ///< next seq a replayed push had before the crash
};

class LinkReceiver {
 public:
  using GridHandler = std::function<void(const multilevel_mapping::LevelGrid&)>;
  using PoseHandler = std::function<void(const geometry_msgs::PoseStamped&)>;

  /// Takes `uplink_topic`'s messages and answers on `ack_topic`.
  LinkReceiver(ros::NodeHandle nh, std::string robot, const std::string& uplink_topic,
               const std::string& ack_topic, GridHandler on_grid, PoseHandler on_pose,
               std::function<void(const ros::Time&)> on_uplink,
               ros_journal::InputJournal* journal = nullptr);

  const link::LinkFigures& figures() const { return figures_; }
  std::uint32_t numPublishers() const { return sub_.getNumPublishers(); }

  /// What was received, applied and held, and the grids deltas apply on: for a checkpoint.
  void saveState(bytes::Writer& out) const;
  /// Restores saveState's bytes; throws InputError and changes nothing when they are bad.
  void loadState(bytes::Reader& in);

 private:
  void onUplink(const multilevel_mapping::LinkUplink& msg);
  void apply(const link::Packet& packet);

  std::string robot_;
  link::InboundStreams streams_;
  std::map<std::string, link::GridImage> grids_;  ///< per stream, as applied
  GridHandler on_grid_;
  PoseHandler on_pose_;
  std::function<void(const ros::Time&)> on_uplink_;
  ros::Subscriber sub_;
  ros::Publisher ack_pub_;
  link::LinkFigures figures_;
  ros_journal::InputJournal* journal_;  // may be null
};

}  // namespace mlm::link_ros
