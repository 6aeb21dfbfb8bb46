#include "multilevel_mapping/ros/link_ros.hpp"

#include "multilevel_mapping/common/errors.hpp"
#include "multilevel_mapping/ros/message_bytes.hpp"
#include "multilevel_mapping/ros/ros_conversions.hpp"

#include <ros/serialization.h>

#include <algorithm>

namespace mlm::link_ros {

namespace {

constexpr char kPoseStream[] = "pose";

std::string gridStream(LevelId level) { return "grid/" + std::to_string(level); }

constexpr char kSenderMagic[4] = {'M', 'L', 'L', 'S'};
constexpr std::uint32_t kSenderFormat = 1;

using ros_bytes::deserialize;
using ros_bytes::serialize;

// A grid's payload: the grid's frame and exact origin pose (a serialized PoseStamped, so that
// the base station's message is the robot's bit for bit), then the encoded cells.
std::vector<std::uint8_t> gridPayload(const multilevel_mapping::LevelGrid& msg,
                                      const std::vector<std::uint8_t>& cells) {
  geometry_msgs::PoseStamped place;
  place.header.frame_id = msg.header.frame_id;
  place.pose = msg.grid.info.origin;
  std::vector<std::uint8_t> payload = serialize(place);
  const auto length = static_cast<std::uint32_t>(payload.size());
  std::vector<std::uint8_t> out(4);
  for (int b = 0; b < 4; ++b) out[static_cast<std::size_t>(b)] = static_cast<std::uint8_t>(length >> (8 * b));
  out.insert(out.end(), payload.begin(), payload.end());
  out.insert(out.end(), cells.begin(), cells.end());
  return out;
}

link::GridImage gridImageOf(const multilevel_mapping::LevelGrid& msg) {
  link::GridImage grid;
  grid.level = msg.level_id;
  grid.level_height_m = msg.level_height_m;
  grid.resolution_m = msg.grid.info.resolution;
  grid.width = static_cast<int>(msg.grid.info.width);
  grid.height = static_cast<int>(msg.grid.info.height);
  grid.origin = toPose2(ros_conversions::fromPoseMsg(msg.grid.info.origin));
  grid.cells = msg.grid.data;
  return grid;
}

}  // namespace

LinkSender::LinkSender(ros::NodeHandle nh, std::string robot, LinkSenderConfig config)
    : nh_(nh),
      robot_(std::move(robot)),
      config_(std::move(config)),
      queue_(link::OutboundQueue::Options{config_.queue_dir,
                                          static_cast<std::size_t>(config_.max_queue_mb) << 20,
                                          config_.resend_after_s, config_.max_resend_after_s}) {
  for (const std::string& problem : queue_.loadProblems()) {
    ROS_WARN("%s: link queue: %s", robot_.c_str(), problem.c_str());
  }
  if (queue_.size() > 0) {
    ROS_INFO("%s: link queue resumed from %s: %zu packets (%zu bytes) wait to be sent",
             robot_.c_str(), config_.queue_dir.c_str(), queue_.size(), queue_.bytesWaiting());
  }
  uplink_pub_ = nh_.advertise<multilevel_mapping::LinkUplink>(topics::kUplink, 100);
  ros::SubscribeOptions options = ros::SubscribeOptions::create<multilevel_mapping::LinkAck>(
      topics::kDownlink, 100,
      [this](const multilevel_mapping::LinkAck::ConstPtr& msg) {
        acks_.push_back(*msg);
        last_downlink_stamp_ = std::max(last_downlink_stamp_, msg->header.stamp);
      },
      ros::VoidPtr(), &downlink_queue_);
  downlink_sub_ = nh_.subscribe(options);
  idle_timer_ = nh_.createWallTimer(ros::WallDuration(0.25), [this](const ros::WallTimerEvent&) { onIdleTimer(); });
}

void LinkSender::onIdleTimer() {
  if (!last_frame_wall_) return;  // nothing to stamp an uplink with before the first frame
  const double idle_s = (ros::WallTime::now() - *last_frame_wall_).toSec();
  if (idle_s < (run_done_ ? 0.2 : 5.0)) return;
  downlink_queue_.callAvailable();
  takeAcks(last_frame_stamp_.toSec() + idle_s);
  // Done once the base station has been told that nothing is left.
  if (queue_.size() == 0 && last_published_queued_ == 0) return;
  // The resend clock runs on in wall time from the last frame.
  publish(last_frame_stamp_, last_frame_stamp_.toSec() + idle_s);
}

void LinkSender::queueGrid(const multilevel_mapping::LevelGrid& msg) {
  link::GridImage grid = gridImageOf(msg);
  if (const std::optional<std::uint64_t> seq = takeReplayedSeq()) {
    levels_[grid.level] = LevelState{std::move(grid), *seq};
    return;
  }
  const std::string stream = gridStream(grid.level);
  const auto it = levels_.find(grid.level);
  const bool delta =
      it != levels_.end() &&
      queue_.bytesWaiting(stream) < static_cast<std::size_t>(config_.snapshot_above_kb) * 1024;
  // encodeGrid falls back to a whole grid when the base does not fit; the kind must say so.
  bool coded_as_delta = false;
  const std::vector<std::uint8_t> cells =
      link::encodeGrid(delta ? &it->second.grid : nullptr, grid, &coded_as_delta);
  std::vector<std::uint8_t> payload = gridPayload(msg, cells);
  LevelState& state = levels_[grid.level];
  state.seq = queue_.push(coded_as_delta ? link::PacketKind::kDelta : link::PacketKind::kSnapshot,
                          stream, state.seq, msg.header.stamp.toSec(), std::move(payload));
  state.grid = std::move(grid);
}

void LinkSender::queuePose(const geometry_msgs::PoseStamped& msg) {
  if (takeReplayedSeq()) return;
  queue_.push(link::PacketKind::kStandalone, kPoseStream, 0, msg.header.stamp.toSec(), serialize(msg));
}

std::optional<std::uint64_t> LinkSender::takeReplayedSeq() {
  if (!replay_seq_ || *replay_seq_ >= queue_.nextSeq()) {
    replay_seq_.reset();
    return std::nullopt;
  }
  return (*replay_seq_)++;
}

bool LinkSender::reportUnsent() const {
  if (queue_.size() == 0) return false;
  ROS_WARN("[%s] %zu packets (%zu bytes) never reached the base station; they stay in %s",
           robot_.c_str(), queue_.size(), queue_.bytesWaiting(), config_.queue_dir.c_str());
  return true;
}

void LinkSender::endReplay() {
  if (!replay_seq_) return;
  if (*replay_seq_ >= queue_.nextSeq()) {  // caught up: every packet queued before is known again
    replay_seq_.reset();
    return;
  }
  ROS_WARN("%s: link: the replay queued %llu packets fewer than the robot had before it died: the "
           "next grids go whole", robot_.c_str(),
           static_cast<unsigned long long>(queue_.nextSeq() - *replay_seq_));
  replay_seq_.reset();
  levels_.clear();
}

void LinkSender::saveState(bytes::Writer& out) const {
  out.header(kSenderMagic, kSenderFormat);
  out.u64(queue_.nextSeq());
  out.u64(raw_sensor_bytes_);
  const link::OutboundQueue::Stats& stats = queue_.stats();
  for (const std::uint64_t count : {stats.packets_sent, stats.bytes_sent, stats.resent, stats.superseded,
                                    stats.dropped_full, stats.acknowledged, stats.not_persisted}) {
    out.u64(count);
  }
  out.u64(levels_.size());
  for (const auto& [level, state] : levels_) {
    out.i32(level);
    out.u64(state.seq);
    const std::vector<std::uint8_t> whole = link::encodeGrid(nullptr, state.grid);
    out.u64(whole.size());
    out.raw(whole.data(), whole.size());
  }
}

void LinkSender::loadState(bytes::Reader& in) {
  in.expectHeader(kSenderMagic, kSenderFormat, "link sender state");
  const std::uint64_t next_seq = in.u64();
  const std::uint64_t raw_sensor_bytes = in.u64();
  link::OutboundQueue::Stats stats;
  for (std::uint64_t* count : {&stats.packets_sent, &stats.bytes_sent, &stats.resent, &stats.superseded,
                               &stats.dropped_full, &stats.acknowledged, &stats.not_persisted}) {
    *count = in.u64();
  }
  std::map<LevelId, LevelState> levels;
  const std::uint64_t count = in.u64();
  if (count > in.left() / 20) in.fail(std::to_string(count) + " levels cannot fit");
  for (std::uint64_t i = 0; i < count; ++i) {
    const LevelId level = in.i32();
    LevelState& state = levels[level];
    state.seq = in.u64();
    if (state.seq >= next_seq) in.fail("a grid's seq " + std::to_string(state.seq) + " not below the next seq");
    const std::uint64_t size = in.u64();
    const std::uint8_t* p = in.raw(size);
    state.grid = link::decodeGrid(nullptr, std::vector<std::uint8_t>(p, p + size),
                                  robot_ + " link sender grid of level " + std::to_string(level));
  }
  if (next_seq > queue_.nextSeq()) {
    in.fail("the queue's next seq is " + std::to_string(queue_.nextSeq()) + ", below the saved " +
            std::to_string(next_seq) + " (a queue folder other than the checkpoint's)");
  }
  raw_sensor_bytes_ = raw_sensor_bytes;
  queue_.restoreStats(stats);
  levels_ = std::move(levels);
  replay_seq_ = next_seq;
}

void LinkSender::warnIfNotPersisted() {
  if (queue_.stats().not_persisted == reported_not_persisted_) return;
  reported_not_persisted_ = queue_.stats().not_persisted;
  ROS_ERROR_THROTTLE(10.0, "%s: link queue: %llu writes to %s failed so far, those packets are kept "
                     "in memory only (a restart would lose them): %s", robot_.c_str(),
                     static_cast<unsigned long long>(reported_not_persisted_), config_.queue_dir.c_str(),
                     queue_.lastPersistError().c_str());
}

void LinkSender::takeAcks(double clock_s) {
  const std::uint64_t before = queue_.stats().acknowledged;
  for (const multilevel_mapping::LinkAck& ack : acks_) {
    queue_.acknowledge(link::Ack{ack.through, std::vector<std::uint64_t>(ack.also.begin(), ack.also.end())});
  }
  acks_.clear();
  if (queue_.stats().acknowledged == before) return;
  // Acknowledgements again after a silence: the link is back, so what waits goes now rather
  // than after its backed-off resend interval.
  if (last_ack_progress_s_ && clock_s - *last_ack_progress_s_ > config_.resend_after_s && queue_.size() > 0) {
    ROS_INFO("%s: link back after %.1f s without acknowledgements: resending the %zu packets "
             "(%zu bytes) that wait", robot_.c_str(), clock_s - *last_ack_progress_s_, queue_.size(),
             queue_.bytesWaiting());
    queue_.resendAll();
  }
  last_ack_progress_s_ = clock_s;
}

void LinkSender::sendFrame(const ros::Time& frame_stamp, bool wait_for_downlink) {
  if (config_.wait_for_downlink && wait_for_downlink) {
    const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(config_.downlink_wait_s);
    while (last_downlink_stamp_ < frame_stamp && ros::ok() && ros::WallTime::now() < deadline) {
      downlink_queue_.callAvailable(ros::WallDuration(0.001));
    }
    if (last_downlink_stamp_ < frame_stamp) {
      ROS_WARN_THROTTLE(10.0, "%s: no acknowledgements on %s for t = %.2f s within %.1f s: sending without them",
                        robot_.c_str(), downlink_sub_.getTopic().c_str(), frame_stamp.toSec(),
                        config_.downlink_wait_s);
    }
  } else {
    downlink_queue_.callAvailable();
  }
  last_frame_stamp_ = frame_stamp;
  last_frame_wall_ = ros::WallTime::now();
  publish(frame_stamp, frame_stamp.toSec());
}

void LinkSender::publish(const ros::Time& stamp, double clock_s) {
  takeAcks(clock_s);
  warnIfNotPersisted();
  multilevel_mapping::LinkUplink msg;
  msg.header.stamp = stamp;
  msg.robot_id = robot_;
  for (const link::Packet* packet : queue_.due(clock_s)) {
    multilevel_mapping::LinkPacket& out = msg.packets.emplace_back();
    out.seq = packet->seq;
    out.kind = static_cast<std::uint8_t>(packet->kind);
    out.base_seq = packet->base_seq;
    out.stream = packet->stream;
    out.stamp = packet->stamp_s;
    out.payload = packet->payload;
  }
  msg.queued = static_cast<std::uint32_t>(queue_.size());
  last_published_queued_ = msg.queued;
  msg.bytes_sent = queue_.stats().bytes_sent;
  msg.packets_resent = queue_.stats().resent;
  msg.raw_sensor_bytes = raw_sensor_bytes_;
  uplink_pub_.publish(msg);
}

LinkReceiver::LinkReceiver(ros::NodeHandle nh, std::string robot, const std::string& uplink_topic,
                           const std::string& ack_topic, GridHandler on_grid, PoseHandler on_pose,
                           std::function<void(const ros::Time&)> on_uplink,
                           ros_journal::InputJournal* journal)
    : robot_(std::move(robot)),
      on_grid_(std::move(on_grid)),
      on_pose_(std::move(on_pose)),
      on_uplink_(std::move(on_uplink)),
      journal_(journal) {
  ack_pub_ = nh.advertise<multilevel_mapping::LinkAck>(ack_topic, 100);
  boost::function<void(const multilevel_mapping::LinkUplink::ConstPtr&)> handle =
      [this](const multilevel_mapping::LinkUplink::ConstPtr& msg) { onUplink(*msg); };
  // Journaled before it is applied and acknowledged: nothing acknowledged is lost when the base
  // station dies before its next checkpoint.
  if (journal_) handle = journal_->wrap<multilevel_mapping::LinkUplink>(uplink_topic, handle);
  sub_ = nh.subscribe<multilevel_mapping::LinkUplink>(uplink_topic, 1000, handle);
}

void LinkReceiver::onUplink(const multilevel_mapping::LinkUplink& msg) {
  figures_.bytes_received += ros::serialization::serializationLength(msg);
  figures_.robot_bytes_sent = std::max(figures_.robot_bytes_sent, msg.bytes_sent);
  figures_.packets_resent = std::max(figures_.packets_resent, msg.packets_resent);
  figures_.raw_sensor_bytes = std::max(figures_.raw_sensor_bytes, msg.raw_sensor_bytes);
  figures_.queued_at_end = msg.queued;
  if (figures_.first_stamp_s < 0) figures_.first_stamp_s = msg.header.stamp.toSec();
  figures_.last_stamp_s = std::max(figures_.last_stamp_s, msg.header.stamp.toSec());
  for (const multilevel_mapping::LinkPacket& in : msg.packets) {
    link::Packet packet;
    packet.seq = in.seq;
    packet.kind = static_cast<link::PacketKind>(std::min<std::uint8_t>(in.kind, 2));
    packet.base_seq = in.base_seq;
    packet.stream = in.stream;
    packet.stamp_s = in.stamp;
    packet.payload = in.payload;
    if (in.seq == 0 || in.kind > 2 || (packet.kind == link::PacketKind::kDelta && in.base_seq >= in.seq)) {
      ROS_ERROR_THROTTLE(5.0, "base_station: %s link packet %llu (kind %u, base %llu) is malformed: dropped",
                         robot_.c_str(), static_cast<unsigned long long>(in.seq), in.kind,
                         static_cast<unsigned long long>(in.base_seq));
      continue;
    }
    for (const link::Packet& ready : streams_.receive(std::move(packet))) apply(ready);
  }
  figures_.duplicates = streams_.stats().duplicates;
  if (!journal_ || !journal_->replaying()) {  // a replayed uplink was acknowledged before
    multilevel_mapping::LinkAck ack;
    ack.header.stamp = msg.header.stamp;
    ack.header.frame_id = ros::this_node::getName();
    ack.robot_id = robot_;
    const link::Ack state = streams_.ack();
    ack.through = state.through;
    ack.also.assign(state.also.begin(), state.also.end());
    ack_pub_.publish(ack);
  }
  if (on_uplink_) on_uplink_(msg.header.stamp);
}

namespace {
constexpr char kReceiverMagic[4] = {'M', 'L', 'L', 'R'};
constexpr std::uint32_t kReceiverFormat = 1;
}  // namespace

void LinkReceiver::saveState(bytes::Writer& out) const {
  out.header(kReceiverMagic, kReceiverFormat);
  streams_.saveState(out);
  out.u64(grids_.size());
  for (const auto& [stream, grid] : grids_) {
    out.str(stream);
    const std::vector<std::uint8_t> whole = link::encodeGrid(nullptr, grid);
    out.u64(whole.size());
    out.raw(whole.data(), whole.size());
  }
  link::writeLinkFigures(out, figures_);
}

void LinkReceiver::loadState(bytes::Reader& in) {
  in.expectHeader(kReceiverMagic, kReceiverFormat, "link receiver state");
  link::InboundStreams streams;
  streams.loadState(in);
  std::map<std::string, link::GridImage> grids;
  const std::uint64_t count = in.u64();
  if (count > in.left() / 12) in.fail(std::to_string(count) + " grids cannot fit");
  for (std::uint64_t i = 0; i < count; ++i) {
    std::string stream = in.str(256);
    const std::uint64_t size = in.u64();
    const std::uint8_t* p = in.raw(size);
    grids[stream] = link::decodeGrid(nullptr, std::vector<std::uint8_t>(p, p + size),
                                     robot_ + " link grid " + stream);
  }
  const link::LinkFigures figures = link::readLinkFigures(in);
  streams_ = std::move(streams);
  grids_ = std::move(grids);
  figures_ = figures;
}

void LinkReceiver::apply(const link::Packet& packet) {
  const std::string where = robot_ + " link packet " + std::to_string(packet.seq) + " (" + packet.stream + ")";
  try {
    if (packet.stream == kPoseStream) {
      on_pose_(deserialize<geometry_msgs::PoseStamped>(packet.payload.data(), packet.payload.size(), where));
      return;
    }
    if (packet.payload.size() < 4) throw InputError(where + ": truncated grid payload");
    const std::size_t place_size = packet.payload[0] | packet.payload[1] << 8 |
                                   packet.payload[2] << 16 | static_cast<std::size_t>(packet.payload[3]) << 24;
    if (place_size > packet.payload.size() - 4) throw InputError(where + ": truncated grid payload");
    const auto place = deserialize<geometry_msgs::PoseStamped>(packet.payload.data() + 4, place_size, where);
    const std::vector<std::uint8_t> cells(packet.payload.begin() + 4 + static_cast<std::ptrdiff_t>(place_size),
                                          packet.payload.end());
    const auto held = grids_.find(packet.stream);
    const link::GridImage* base =
        packet.kind == link::PacketKind::kDelta && held != grids_.end() ? &held->second : nullptr;
    link::GridImage grid = link::decodeGrid(base, cells, where);
    multilevel_mapping::LevelGrid msg;
    msg.header.stamp = ros::Time(packet.stamp_s);
    msg.header.frame_id = place.header.frame_id;
    msg.robot_id = robot_;
    msg.level_id = grid.level;
    msg.level_height_m = grid.level_height_m;
    msg.grid.header = msg.header;
    msg.grid.info.map_load_time = msg.header.stamp;
    msg.grid.info.resolution = static_cast<float>(grid.resolution_m);
    msg.grid.info.width = static_cast<std::uint32_t>(grid.width);
    msg.grid.info.height = static_cast<std::uint32_t>(grid.height);
    msg.grid.info.origin = place.pose;
    msg.grid.data = grid.cells;
    grids_[packet.stream] = std::move(grid);
    on_grid_(msg);
  } catch (const InputError& e) {
    // A packet that cannot be applied is dropped; a delta stream then waits for the next
    // snapshot (the robot sends one when its queue of increments grows).
    ROS_ERROR_THROTTLE(5.0, "base_station: %s", e.what());
  }
}

}  // namespace mlm::link_ros
