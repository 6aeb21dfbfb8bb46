// Store-and-forward: numbering, acknowledgements, resends, the on-disk queue, duplicates and
// ordering; and a lossy link with a 60 s outage that must end with the base station holding the
// robot's grid bit for bit and every pose once.
#include "multilevel_mapping/common/store_forward.hpp"

#include "multilevel_mapping/common/grid_delta.hpp"
#include "multilevel_mapping/common/link_config.hpp"
#include "test_helpers.hpp"

#include <gtest/gtest.h>

#include <deque>
#include <filesystem>
#include <fstream>
#include <random>

namespace {

namespace fs = std::filesystem;
using mlm::link::Ack;
using mlm::link::InboundStreams;
using mlm::link::OutboundQueue;
using mlm::link::Packet;
using mlm::link::PacketKind;
using mlm::test::has;
using mlm::test::inputErrorOf;

std::vector<std::uint8_t> bytesOf(const std::string& text) { return {text.begin(), text.end()}; }

// A fresh folder under the test's temp dir.
fs::path freshDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                       ("mlm_store_forward_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

Packet packetWith(std::uint64_t seq, PacketKind kind, std::uint64_t base, const std::string& stream) {
  Packet p;
  p.seq = seq;
  p.kind = kind;
  p.base_seq = base;
  p.stream = stream;
  p.stamp_s = 0.1 * static_cast<double>(seq);
  p.payload = bytesOf("payload " + std::to_string(seq));
  return p;
}

TEST(Packet, RoundTripsAndRejectsCorruption) {
  const Packet p = packetWith(42, PacketKind::kDelta, 40, "grid/3");
  const auto bytes = mlm::link::serializePacket(p);
  EXPECT_EQ(bytes.size(), mlm::link::wireSize(p));
  EXPECT_EQ(mlm::link::parsePacket(bytes, "w"), p);
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    auto flipped = bytes;
    flipped[i] ^= 0x01;
    EXPECT_TRUE(has(inputErrorOf([&] { mlm::link::parsePacket(flipped, "w"); }), "w: "))
        << "byte " << i;
  }
  auto cut = bytes;
  cut.resize(10);
  EXPECT_TRUE(has(inputErrorOf([&] { mlm::link::parsePacket(cut, "w"); }), "truncated"));
}

TEST(OutboundQueue, NumbersResendsAndForgetsWhatIsAcknowledged) {
  OutboundQueue queue(OutboundQueue::Options{"", 1u << 20, 2.0, 30.0});
  EXPECT_EQ(queue.push(PacketKind::kStandalone, "pose", 0, 0.0, bytesOf("a")), 1u);
  EXPECT_EQ(queue.push(PacketKind::kStandalone, "pose", 0, 0.1, bytesOf("b")), 2u);
  EXPECT_EQ(queue.push(PacketKind::kStandalone, "pose", 0, 0.2, bytesOf("c")), 3u);
  EXPECT_EQ(queue.due(0.0).size(), 3u);
  EXPECT_TRUE(queue.due(1.0).empty());  // sent 1 s ago: not yet
  queue.acknowledge(Ack{1, {3}});
  const auto again = queue.due(2.5);
  ASSERT_EQ(again.size(), 1u);
  EXPECT_EQ(again[0]->seq, 2u);
  EXPECT_EQ(queue.stats().resent, 1u);
  queue.resendAll();
  EXPECT_EQ(queue.due(2.6).size(), 1u);
  queue.acknowledge(Ack{3, {}});
  EXPECT_EQ(queue.size(), 0u);
  EXPECT_EQ(queue.bytesWaiting(), 0u);
  EXPECT_EQ(queue.stats().acknowledged, 3u);
}

TEST(OutboundQueue, ResendsBackOffUntilTheLinkIsSeenBack) {
  OutboundQueue queue(OutboundQueue::Options{"", 1u << 20, 1.0, 8.0});
  queue.push(PacketKind::kStandalone, "pose", 0, 0.0, bytesOf("a"));
  std::vector<double> sends;
  for (double t = 0.0; t < 40.0; t += 0.5) {
    if (!queue.due(t).empty()) sends.push_back(t);
  }
  // Sent at 0, then after 1, 2, 4, 8, 8, ... s.
  EXPECT_EQ(sends, (std::vector<double>{0, 1, 3, 7, 15, 23, 31, 39}));
  queue.resendAll();
  EXPECT_EQ(queue.due(39.5).size(), 1u);
  EXPECT_TRUE(queue.due(40.0).empty());
  EXPECT_EQ(queue.due(40.5).size(), 1u);  // the interval started over at 1 s
}

TEST(OutboundQueue, ASnapshotSupersedesItsStreamOnly) {
  OutboundQueue queue(OutboundQueue::Options{});
  queue.push(PacketKind::kSnapshot, "grid/0", 0, 0, bytesOf("g0"));
  queue.push(PacketKind::kDelta, "grid/0", 1, 1, bytesOf("d1"));
  queue.push(PacketKind::kSnapshot, "grid/1", 0, 1, bytesOf("h0"));
  queue.push(PacketKind::kStandalone, "pose", 0, 1, bytesOf("p"));
  queue.push(PacketKind::kSnapshot, "grid/0", 0, 2, bytesOf("g5"));
  std::vector<std::uint64_t> seqs;
  for (const Packet* p : queue.due(0)) seqs.push_back(p->seq);
  EXPECT_EQ(seqs, (std::vector<std::uint64_t>{3, 4, 5}));
  EXPECT_EQ(queue.stats().superseded, 2u);
}

TEST(OutboundQueue, TheByteBoundDropsOldStandalonePacketsOnly) {
  OutboundQueue queue(OutboundQueue::Options{"", 400, 2.0, 30.0});
  queue.push(PacketKind::kSnapshot, "grid/0", 0, 0, std::vector<std::uint8_t>(200, 1));
  for (int i = 0; i < 10; ++i) {
    queue.push(PacketKind::kStandalone, "pose", 0, i, std::vector<std::uint8_t>(20, 2));
  }
  EXPECT_LE(queue.bytesWaiting(), 400u);
  EXPECT_GT(queue.stats().dropped_full, 0u);
  const auto due = queue.due(0);
  ASSERT_FALSE(due.empty());
  EXPECT_EQ(due.front()->seq, 1u);             // the grid stays
  EXPECT_EQ(due.back()->seq, 11u);             // the newest pose stays
}

TEST(OutboundQueue, ResumesFromItsFolderAfterACrash) {
  const fs::path dir = freshDir("resume");
  {
    OutboundQueue queue(OutboundQueue::Options{dir.string(), 1u << 20, 2.0, 30.0});
    for (int i = 0; i < 5; ++i) queue.push(PacketKind::kStandalone, "pose", 0, i, bytesOf("p" + std::to_string(i)));
    queue.due(0);
    queue.acknowledge(Ack{2, {}});
  }  // the process dies here: nothing is flushed on purpose
  OutboundQueue queue(OutboundQueue::Options{dir.string(), 1u << 20, 2.0, 30.0});
  EXPECT_TRUE(queue.loadProblems().empty());
  std::vector<std::uint64_t> seqs;
  for (const Packet* p : queue.due(0)) seqs.push_back(p->seq);
  EXPECT_EQ(seqs, (std::vector<std::uint64_t>{3, 4, 5}));
  EXPECT_EQ(queue.push(PacketKind::kStandalone, "pose", 0, 9, bytesOf("new")), 6u);
  // Everything acknowledged: a restart still never hands out an old seq again.
  queue.acknowledge(Ack{6, {}});
  OutboundQueue empty(OutboundQueue::Options{dir.string(), 1u << 20, 2.0, 30.0});
  EXPECT_EQ(empty.size(), 0u);
  EXPECT_EQ(empty.nextSeq(), 7u);
  fs::remove_all(dir);
}

TEST(OutboundQueue, SkipsAndNamesAFileItCannotReadBack) {
  const fs::path dir = freshDir("corrupt");
  {
    OutboundQueue queue(OutboundQueue::Options{dir.string(), 1u << 20, 2.0, 30.0});
    queue.push(PacketKind::kStandalone, "pose", 0, 0, bytesOf("kept"));
    queue.push(PacketKind::kStandalone, "pose", 0, 1, bytesOf("torn"));
  }
  const fs::path torn = dir / "00000000000000000002.pkt";
  ASSERT_TRUE(fs::exists(torn));
  fs::resize_file(torn, 9);
  OutboundQueue queue(OutboundQueue::Options{dir.string(), 1u << 20, 2.0, 30.0});
  ASSERT_EQ(queue.loadProblems().size(), 1u);
  EXPECT_TRUE(has(queue.loadProblems()[0], torn.string()));
  EXPECT_EQ(queue.size(), 1u);
  EXPECT_EQ(queue.nextSeq(), 3u);  // seq 2 is not handed out again
  fs::remove_all(dir);
}

TEST(OutboundQueue, AFolderThatCannotBeWrittenKeepsPacketsInMemory) {
  const fs::path dir = freshDir("readonly");
  OutboundQueue queue(OutboundQueue::Options{dir.string(), 1u << 20, 2.0, 30.0});
  queue.push(PacketKind::kStandalone, "pose", 0, 0, bytesOf("on disk"));
  fs::remove_all(dir);  // the disk goes away under the robot
  std::ofstream(dir.string()) << "a file where the folder was";
  EXPECT_EQ(queue.push(PacketKind::kStandalone, "pose", 0, 1, bytesOf("in memory")), 2u);
  EXPECT_EQ(queue.stats().not_persisted, 1u);
  EXPECT_TRUE(has(queue.lastPersistError(), "cannot write the link queue file"));
  EXPECT_EQ(queue.due(0).size(), 2u);  // both still go out
  fs::remove(dir);
}

TEST(OutboundQueue, AFolderItCannotMakeIsAnError) {
  const fs::path file = freshDir("file");
  std::ofstream(file.string()) << "not a folder";
  EXPECT_TRUE(has(inputErrorOf([&] { OutboundQueue q(OutboundQueue::Options{file.string(), 1, 1, 1}); }),
                  "cannot make the link queue folder"));
  fs::remove(file);
}

TEST(InboundStreams, DiscardsDuplicatesAndAppliesDeltasInOrder) {
  InboundStreams in;
  EXPECT_EQ(in.receive(packetWith(1, PacketKind::kSnapshot, 0, "grid/0")).size(), 1u);
  // 3 (on 2) comes before 2 (on 1): held back, then both in order.
  EXPECT_TRUE(in.receive(packetWith(3, PacketKind::kDelta, 2, "grid/0")).empty());
  EXPECT_EQ(in.heldBack(), 1u);
  EXPECT_EQ(in.receive(packetWith(4, PacketKind::kStandalone, 0, "pose")).size(), 1u);
  const auto ready = in.receive(packetWith(2, PacketKind::kDelta, 1, "grid/0"));
  ASSERT_EQ(ready.size(), 2u);
  EXPECT_EQ(ready[0].seq, 2u);
  EXPECT_EQ(ready[1].seq, 3u);
  EXPECT_TRUE(in.receive(packetWith(2, PacketKind::kDelta, 1, "grid/0")).empty());
  EXPECT_TRUE(in.receive(packetWith(4, PacketKind::kStandalone, 0, "pose")).empty());
  EXPECT_EQ(in.stats().duplicates, 2u);
  EXPECT_EQ(in.ack().through, 4u);
  EXPECT_TRUE(in.ack().also.empty());
}

TEST(InboundStreams, ASnapshotReplacesMissingDeltas) {
  InboundStreams in;
  in.receive(packetWith(1, PacketKind::kSnapshot, 0, "grid/0"));
  EXPECT_TRUE(in.receive(packetWith(5, PacketKind::kDelta, 4, "grid/0")).empty());  // 2..4 lost
  const auto ready = in.receive(packetWith(6, PacketKind::kSnapshot, 0, "grid/0"));
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_EQ(ready[0].seq, 6u);
  EXPECT_EQ(in.heldBack(), 0u);
  EXPECT_TRUE(in.receive(packetWith(3, PacketKind::kDelta, 2, "grid/0")).empty());  // late
  EXPECT_EQ(in.appliedSeq("grid/0"), 6u);
  const Ack ack = in.ack();
  EXPECT_EQ(ack.through, 1u);
  EXPECT_EQ(ack.also, (std::vector<std::uint64_t>{3, 5, 6}));
}

// A receiver restored from its state (a base station restarted from its checkpoint) goes on
// exactly as the one that saved it: the same packets applied, the same acks, duplicates still
// discarded and held deltas still held.
TEST(InboundStreams, ARestoredReceiverGoesOnAsTheOneThatSavedIt) {
  InboundStreams original;
  original.receive(packetWith(1, PacketKind::kSnapshot, 0, "grid/0"));
  original.receive(packetWith(2, PacketKind::kStandalone, 0, "pose"));
  original.receive(packetWith(4, PacketKind::kDelta, 3, "grid/0"));  // held: 3 is missing
  original.receive(packetWith(6, PacketKind::kStandalone, 0, "pose"));
  mlm::bytes::Writer out;
  original.saveState(out);
  InboundStreams restored;
  mlm::bytes::Reader in(out.data(), "state");
  restored.loadState(in);
  EXPECT_TRUE(in.atEnd());
  EXPECT_EQ(restored.heldBack(), 1u);
  EXPECT_EQ(restored.ack().through, original.ack().through);
  EXPECT_EQ(restored.ack().also, original.ack().also);
  for (const Packet& next : {packetWith(2, PacketKind::kStandalone, 0, "pose"),
                             packetWith(3, PacketKind::kDelta, 1, "grid/0"),
                             packetWith(5, PacketKind::kDelta, 4, "grid/0")}) {
    EXPECT_EQ(restored.receive(next), original.receive(next)) << next.seq;
  }
  EXPECT_EQ(restored.stats().duplicates, 1u);
  EXPECT_EQ(restored.appliedSeq("grid/0"), 5u);
  EXPECT_EQ(restored.ack().through, 6u);

  // Cut short or foreign: an InputError, and the receiver is left as it was.
  const auto bytes = out.data();
  for (std::size_t size = 0; size < bytes.size(); ++size) {
    const std::vector<std::uint8_t> cut(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(size));
    mlm::bytes::Reader cut_in(cut, "ckpt");
    EXPECT_TRUE(has(inputErrorOf([&] { restored.loadState(cut_in); }), "ckpt")) << size;
  }
  EXPECT_EQ(restored.ack().through, 6u);
}

TEST(LinkSenderConfig, ReadsEveryKeyAndNamesABadOne) {
  mlm::ConfigReader reader = mlm::ConfigReader::fromString(
      "{enabled: true, queue_dir: /tmp/q, resend_after_s: 1.5, max_resend_after_s: 12, "
      "max_queue_mb: 8, snapshot_above_kb: 64, wait_for_downlink: true, downlink_wait_s: 3}",
      "follower.yaml: link");
  mlm::link::LinkSenderConfig config;
  mlm::link::loadLinkSenderConfig(reader, config);
  EXPECT_TRUE(config.enabled);
  EXPECT_EQ(config.queue_dir, "/tmp/q");
  EXPECT_DOUBLE_EQ(config.resend_after_s, 1.5);
  EXPECT_DOUBLE_EQ(config.max_resend_after_s, 12.0);
  EXPECT_EQ(config.max_queue_mb, 8);
  EXPECT_EQ(config.snapshot_above_kb, 64);
  EXPECT_TRUE(config.wait_for_downlink);
  EXPECT_DOUBLE_EQ(config.downlink_wait_s, 3.0);
  const auto error = [](const std::string& yaml) {
    return inputErrorOf([&] {
      mlm::ConfigReader r = mlm::ConfigReader::fromString(yaml, "follower.yaml: link");
      mlm::link::LinkSenderConfig c;
      mlm::link::loadLinkSenderConfig(r, c);
    });
  };
  EXPECT_TRUE(has(error("{resend_after_s: 0}"), "follower.yaml: link: resend_after_s: must be a positive"));
  EXPECT_TRUE(has(error("{resend_after_s: 5, max_resend_after_s: 2}"), "max_resend_after_s: must be a number of seconds >= resend_after_s"));
  EXPECT_TRUE(has(error("{max_queue_mb: 0}"), "max_queue_mb: must be in [1, 65536]"));
  EXPECT_TRUE(has(error("{snapshot_above_kb: 0}"), "snapshot_above_kb: must be at least 1"));
  EXPECT_TRUE(has(error("{downlink_wait_s: -1}"), "downlink_wait_s: must be a positive"));
  EXPECT_TRUE(has(error("{resend_s: 1}"), "resend_s"));
}

// ---- A lossy link end to end --------------------------------------------------------------

using mlm::link::GridImage;

// The robot side of the protocol as a node would run it: a delta on the grid last queued,
// a snapshot when the stream's queue grows past `snapshot_above_bytes`.
struct Robot {
  OutboundQueue queue;
  std::optional<GridImage> last_queued;
  std::uint64_t last_grid_seq = 0;
  std::size_t snapshot_above_bytes;
  std::size_t grid_bytes_queued = 0;

  void sendGrid(const GridImage& grid, double t) {
    const bool delta = last_queued && queue.bytesWaiting("grid/1") < snapshot_above_bytes;
    auto payload = mlm::link::encodeGrid(delta ? &*last_queued : nullptr, grid);
    grid_bytes_queued += payload.size();
    last_grid_seq = queue.push(delta ? PacketKind::kDelta : PacketKind::kSnapshot, "grid/1",
                               last_grid_seq, t, std::move(payload));
    last_queued = grid;
  }
};

struct Station {
  InboundStreams streams;
  std::optional<GridImage> grid;
  std::vector<double> poses;

  void take(Packet packet) {
    for (Packet& p : streams.receive(std::move(packet))) {
      if (p.stream == "pose") {
        poses.push_back(p.stamp_s);
      } else {
        grid = mlm::link::decodeGrid(p.kind == PacketKind::kDelta ? &*grid : nullptr, p.payload,
                                     p.stream);
      }
    }
  }
};

struct LinkRun {
  GridImage final_grid;
  std::optional<GridImage> received;
  std::size_t poses_sent = 0;
  std::vector<double> poses_received;
  std::size_t grid_bytes_queued = 0;  ///< increments and snapshots as queued
  std::size_t whole_grid_bytes = 0;   ///< the same grids, each sent whole
  OutboundQueue::Stats stats;
};

// 300 s of a robot mapping at 10 Hz (a grid every second, growing), over a link that drops
// `drop` of the packets each way, delays them 0.2-0.6 s (so they also come out of order), and is
// down from `outage_from_s` to `outage_to_s`. The robot process restarts at `restart_at_s`
// (< 0: never) from its on-disk queue.
LinkRun runLink(double drop, double outage_from_s, double outage_to_s, double restart_at_s,
                const std::string& dir) {
  std::mt19937 map_rng(11), link_rng(12);  // apart, so that the link never changes the map
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const auto lost = [&] { return uniform(link_rng) < drop; };
  const auto delay = [&] { return 0.2 + 0.4 * uniform(link_rng); };
  auto robot = std::make_unique<Robot>(
      Robot{OutboundQueue(OutboundQueue::Options{dir, 64u << 20, 1.0, 8.0}), {}, 0, 256u << 10});
  Station station;
  std::multimap<double, Packet> to_station;  // arrival time -> packet
  std::multimap<double, Ack> to_robot;
  LinkRun run;

  GridImage grid;
  grid.level = 1;
  grid.width = 100;
  grid.height = 100;
  grid.cells.assign(100 * 100, -1);
  const double dt = 0.1;
  for (int step = 0; step <= 3000; ++step) {
    const double t = step * dt;
    const bool up = t < outage_from_s || t >= outage_to_s;
    if (restart_at_s >= 0 && std::abs(t - restart_at_s) < dt / 2) {
      // The robot's process dies and comes back: only the queue folder survives. Its map
      // process is assumed to come back with its map (a separate item), so the grid is kept;
      // what it last queued is not, so it starts the stream with a snapshot.
      robot = std::make_unique<Robot>(
          Robot{OutboundQueue(OutboundQueue::Options{dir, 64u << 20, 1.0, 8.0}), {}, 0, 256u << 10});
      EXPECT_TRUE(robot->queue.loadProblems().empty());
    }
    // Mapping: cells change near a moving robot; the grid grows now and then.
    const int col = 10 + (step / 4) % 80, row = 10 + (step / 300) * 8 % 80;
    for (int k = 0; k < 5; ++k) {
      const std::size_t cell = static_cast<std::size_t>(row + k) * grid.width + col + k;
      grid.cells[cell] = static_cast<std::int8_t>(uniform(map_rng) < 0.3 ? 100 : 0);
    }
    if (step % 700 == 350) {
      GridImage bigger = grid;
      bigger.width += 64;
      bigger.cells.assign(static_cast<std::size_t>(bigger.width) * bigger.height, -1);
      for (int r = 0; r < grid.height; ++r) {
        std::copy_n(grid.cells.begin() + r * grid.width, grid.width, bigger.cells.begin() + r * bigger.width);
      }
      grid = bigger;
    }
    robot->queue.push(PacketKind::kStandalone, "pose", 0, t, std::vector<std::uint8_t>(60, 7));
    ++run.poses_sent;
    if (step % 10 == 0) {
      robot->sendGrid(grid, t);
      run.whole_grid_bytes += mlm::link::encodeGrid(nullptr, grid).size();
    }

    for (const Packet* p : robot->queue.due(t)) {
      if (up && !lost()) to_station.emplace(t + delay(), *p);
    }
    for (auto it = to_station.begin(); it != to_station.end() && it->first <= t;) {
      station.take(it->second);
      it = to_station.erase(it);
    }
    if (up && !lost()) to_robot.emplace(t + delay(), station.streams.ack());
    for (auto it = to_robot.begin(); it != to_robot.end() && it->first <= t;) {
      robot->queue.acknowledge(it->second);
      it = to_robot.erase(it);
    }
  }
  // The link stays up until the queue is empty (at most 60 s more).
  for (double t = 300.1; t < 360 && robot->queue.size() > 0; t += dt) {
    for (const Packet* p : robot->queue.due(t)) {
      if (!lost()) station.take(*p);
    }
    if (!lost()) robot->queue.acknowledge(station.streams.ack());
  }
  run.final_grid = grid;
  run.received = station.grid;
  run.poses_received = station.poses;
  run.stats = robot->queue.stats();
  run.grid_bytes_queued = robot->grid_bytes_queued;
  EXPECT_EQ(robot->queue.size(), 0u) << "the queue never drained";
  return run;
}

void expectEverythingArrived(const LinkRun& run) {
  ASSERT_TRUE(run.received.has_value());
  EXPECT_TRUE(*run.received == run.final_grid) << "the base station's grid differs";
  EXPECT_EQ(run.poses_received.size(), run.poses_sent);
  std::vector<double> sorted = run.poses_received;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(std::adjacent_find(sorted.begin(), sorted.end()), sorted.end()) << "a pose came twice";
}

TEST(LossyLink, A60sOutageLosesNothing) {
  const LinkRun clean = runLink(0.0, 1e9, 1e9, -1, "");
  const LinkRun outage = runLink(0.2, 120.0, 180.0, -1, "");
  expectEverythingArrived(clean);
  expectEverythingArrived(outage);
  EXPECT_TRUE(*outage.received == *clean.received);
  EXPECT_GT(outage.stats.resent, 0u);
}

TEST(LossyLink, ARobotRestartMidOutageLosesNothing) {
  const fs::path dir = freshDir("link_restart");
  const LinkRun run = runLink(0.2, 120.0, 180.0, 150.0, dir.string());
  expectEverythingArrived(run);
  fs::remove_all(dir);
}

TEST(LossyLink, IncrementsCostFarLessThanWholeGrids) {
  // Grids as increments against the same grids sent whole every second, on a perfect link.
  const LinkRun run = runLink(0.0, 1e9, 1e9, -1, "");
  EXPECT_LT(run.grid_bytes_queued * 3, run.whole_grid_bytes)
      << run.grid_bytes_queued << " B of increments, " << run.whole_grid_bytes << " B whole";
}

}  // namespace
