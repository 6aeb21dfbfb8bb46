// Store-and-forward over a lossy robot -> base station link. The robot numbers what it sends,
// keeps it in a bounded queue on disk until the base station acknowledges it, and resends what
// is not acknowledged; the base station discards duplicates and applies each stream's packets in
// order. ROS-free.
//
// Streams: every packet belongs to a named stream ("grid/0", "pose", ...) and is one of
//   - kStandalone: delivered once each, in any order (poses, events);
//   - kSnapshot:   the whole state of its stream; it supersedes every earlier packet of the
//                  stream, so the queue drops those still waiting (a full grid);
//   - kDelta:      applies on top of packet `base_seq` of its stream (a grid increment); the
//                  receiver holds it back until that base is applied, or drops it when a
//                  newer snapshot has been.
#pragma once

#include "multilevel_mapping/common/byte_io.hpp"

#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace mlm::link {

enum class PacketKind : std::uint8_t { kStandalone = 0, kSnapshot = 1, kDelta = 2 };

struct Packet {
  std::uint64_t seq = 0;       ///< per sender, from 1, never reused (not across restarts either)
  PacketKind kind = PacketKind::kStandalone;
  std::uint64_t base_seq = 0;  ///< kDelta: the packet of the same stream it applies on
  std::string stream;          ///< e.g. "grid/0"
  double stamp_s = 0.0;        ///< when it was made (sim or ROS time) [s]
  std::vector<std::uint8_t> payload;

  bool operator==(const Packet& other) const;
};

/// Bytes of a packet on the wire (serializePacket's size).
std::size_t wireSize(const Packet& packet);
/// Packet to bytes and back, with a CRC-32 over all of it; parsePacket throws InputError
/// "<where>: byte N: <problem>" on truncated or corrupt bytes.
std::vector<std::uint8_t> serializePacket(const Packet& packet);
Packet parsePacket(const std::vector<std::uint8_t>& bytes, const std::string& where);

/// What the receiver has: every seq <= `through`, and the seqs in `also` above it.
struct Ack {
  std::uint64_t through = 0;
  std::vector<std::uint64_t> also;
};

/// The robot's side: a bounded queue of packets not yet acknowledged, optionally persisted.
class OutboundQueue {
 public:
  struct Options {
    /// Folder for the queue (created when missing); empty: memory only. A queue made on a
    /// folder that holds an earlier queue resumes it: its packets wait again and new seqs
    /// continue after the highest one ever handed out there.
    std::string directory;
    /// Bound on the bytes waiting. Above it the oldest kStandalone packets are dropped (and
    /// counted); snapshots and deltas are not, since a robot bounds those by sending a snapshot.
    std::size_t max_bytes = 64u << 20;
    /// A packet sent and not acknowledged after this long is sent again [s]; each further
    /// resend waits twice as long as the one before, up to `max_resend_after_s`, so that a
    /// long outage does not fill the link with resends (resendAll starts over).
    double resend_after_s = 2.0;
    double max_resend_after_s = 30.0;
  };
  struct Stats {
    std::uint64_t packets_sent = 0;   ///< sends, resends included
    std::uint64_t bytes_sent = 0;     ///< wire bytes of those sends
    std::uint64_t resent = 0;         ///< sends of a packet already sent once
    std::uint64_t superseded = 0;     ///< packets dropped unsent or unacknowledged by a snapshot
    std::uint64_t dropped_full = 0;   ///< kStandalone packets dropped for the byte bound
    std::uint64_t acknowledged = 0;
    std::uint64_t not_persisted = 0;  ///< writes to the folder that failed (kept in memory)
  };

  /// Throws InputError naming the folder when it cannot be made or written. Files in it that
  /// cannot be read back (a crash mid-write, a disk error) are skipped and listed in
  /// `loadProblems()`.
  explicit OutboundQueue(Options options);

  /// Queues a packet (its seq is assigned here and returned) and writes it to disk before
  /// returning, so a crash after push loses nothing. A write that fails keeps the packet in
  /// memory only: counted in stats().not_persisted, the message in lastPersistError().
  std::uint64_t push(PacketKind kind, const std::string& stream, std::uint64_t base_seq,
                     double stamp_s, std::vector<std::uint8_t> payload);
  /// The packets to put on the link at `now_s`: those never sent, and those whose resend
  /// interval has passed, in seq order; each is counted as sent at `now_s`.
  std::vector<const Packet*> due(double now_s);
  /// Marks sent packets as lost and starts their resend intervals over, so the next `due`
  /// sends them again at once (the link was seen to come back).
  void resendAll();
  /// Removes what the receiver acknowledges (from memory and disk).
  void acknowledge(const Ack& ack);

  std::size_t size() const { return waiting_.size(); }
  std::size_t bytesWaiting() const { return bytes_waiting_; }
  /// Bytes waiting in one stream.
  std::size_t bytesWaiting(const std::string& stream) const;
  const Stats& stats() const { return stats_; }
  /// Counts from a checkpoint of the robot, so that a restarted one reports the whole run.
  void restoreStats(const Stats& stats) { stats_ = stats; }
  const std::vector<std::string>& loadProblems() const { return load_problems_; }
  const std::string& lastPersistError() const { return last_persist_error_; }
  /// The next seq push will hand out.
  std::uint64_t nextSeq() const { return next_seq_; }

 private:
  struct Entry {
    Packet packet;
    std::optional<double> sent_at_s;
    std::size_t bytes = 0;
    int sends = 0;
  };
  void erase(std::map<std::uint64_t, Entry>::iterator it);
  void persistNextSeq();
  std::string fileOf(std::uint64_t seq) const;

  Options options_;
  std::map<std::uint64_t, Entry> waiting_;
  std::map<std::string, std::size_t> stream_bytes_;
  std::size_t bytes_waiting_ = 0;
  std::uint64_t next_seq_ = 1;
  Stats stats_;
  std::vector<std::string> load_problems_;
  std::string last_persist_error_;
};

/// What the base station knows of one robot's link (report.json's `link.<robot>`).
struct LinkFigures {
  std::uint64_t robot_bytes_sent = 0;   ///< by the robot, resends included, as it last said
  std::uint64_t bytes_received = 0;     ///< wire bytes of the uplinks delivered
  std::uint64_t packets_resent = 0;     ///< as the robot last said
  std::uint64_t duplicates = 0;         ///< received twice and discarded
  std::uint64_t raw_sensor_bytes = 0;   ///< every raw scan the robot consumed, as it last said
  std::uint32_t queued_at_end = 0;      ///< packets the robot still held, as it last said
  double first_stamp_s = -1.0;          ///< of the uplinks delivered (-1: none yet)
  double last_stamp_s = -1.0;
  double durationS() const { return first_stamp_s < 0.0 ? 0.0 : last_stamp_s - first_stamp_s; }
};
void writeLinkFigures(bytes::Writer& out, const LinkFigures& figures);
/// Throws InputError when `in` is cut short.
LinkFigures readLinkFigures(bytes::Reader& in);

/// The base station's side, one per robot: discards duplicates, orders each stream, acks.
class InboundStreams {
 public:
  struct Stats {
    std::uint64_t received = 0;    ///< packets handed to receive()
    std::uint64_t duplicates = 0;  ///< already received (a resend whose ack was lost)
    std::uint64_t stale = 0;       ///< deltas or snapshots older than what is applied
    std::uint64_t applied = 0;     ///< packets handed out to apply
  };

  /// Takes one received packet; returns the packets that can now be applied, in order (it,
  /// and held-back deltas it unblocks), or nothing (a duplicate, a stale packet, a delta
  /// whose base is missing, which is held back).
  std::vector<Packet> receive(Packet packet);
  /// The acknowledgement to send back: every packet received so far, held-back ones included.
  Ack ack() const;
  /// Packets held back for a missing base.
  std::size_t heldBack() const;
  /// The seq last applied in a stream (0: none).
  std::uint64_t appliedSeq(const std::string& stream) const;
  const Stats& stats() const { return stats_; }

  /// Writes what was received, applied and held back, for the base station's checkpoint.
  void saveState(bytes::Writer& out) const;
  /// Restores what saveState wrote. Throws InputError ("<where>: byte N: <problem>") on a
  /// truncated, corrupt or other-format state, and then changes nothing.
  void loadState(bytes::Reader& in);

 private:
  void markReceived(std::uint64_t seq);

  std::uint64_t through_ = 0;         ///< every seq <= through_ was received
  std::set<std::uint64_t> above_;     ///< received seqs > through_ + 1
  std::map<std::string, std::uint64_t> applied_;
  std::map<std::string, std::map<std::uint64_t, Packet>> held_;  ///< stream -> base_seq -> delta
  Stats stats_;
};

}  // namespace mlm::link
