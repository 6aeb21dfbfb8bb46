#include "multilevel_mapping/common/store_forward.hpp"

#include "multilevel_mapping/common/byte_io.hpp"
#include "multilevel_mapping/common/errors.hpp"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>

namespace mlm::link {

namespace fs = std::filesystem;

namespace {

// Wire layout: "MLPK", u8 format, u8 kind, u64 seq, u64 base_seq, f64 stamp, str stream,
// u32 payload size, payload, u32 CRC-32 of everything before it.
constexpr char kMagic[4] = {'M', 'L', 'P', 'K'};
constexpr std::uint8_t kFormat = 1;
constexpr std::size_t kMaxStreamName = 256;
constexpr std::size_t kHeaderBytes = 4 + 1 + 1 + 8 + 8 + 8 + 4 + 4 + 4;
constexpr const char* kNextSeqFile = "next_seq";
constexpr const char* kPacketSuffix = ".pkt";

std::uint32_t crcOf(const std::uint8_t* data, std::size_t size) {
  return static_cast<std::uint32_t>(crc32(0L, data, static_cast<uInt>(size)));
}

// Writes `bytes` to `path` through a temporary file and a rename, so a crash leaves either the
// old file or the new one, never half of one.
void writeAtomically(const fs::path& path, const std::vector<std::uint8_t>& bytes) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) throw InputError(tmp.string() + ": cannot write the link queue file");
  }
  std::error_code error;
  fs::rename(tmp, path, error);
  if (error) throw InputError(path.string() + ": cannot write the link queue file: " + error.message());
}

std::vector<std::uint8_t> readFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot be read");
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in), {});
}

}  // namespace

bool Packet::operator==(const Packet& other) const {
  return seq == other.seq && kind == other.kind && base_seq == other.base_seq &&
         stream == other.stream && stamp_s == other.stamp_s && payload == other.payload;
}

std::size_t wireSize(const Packet& packet) {
  return kHeaderBytes + packet.stream.size() + packet.payload.size();
}

std::vector<std::uint8_t> serializePacket(const Packet& packet) {
  bytes::Writer out;
  out.data().reserve(wireSize(packet));
  out.raw(kMagic, 4);
  out.u8(kFormat);
  out.u8(static_cast<std::uint8_t>(packet.kind));
  out.u64(packet.seq);
  out.u64(packet.base_seq);
  out.f64(packet.stamp_s);
  out.str(packet.stream);
  out.u32(static_cast<std::uint32_t>(packet.payload.size()));
  out.raw(packet.payload.data(), packet.payload.size());
  out.u32(crcOf(out.data().data(), out.data().size()));
  return std::move(out.data());
}

Packet parsePacket(const std::vector<std::uint8_t>& bytes, const std::string& where) {
  if (bytes.size() < kHeaderBytes) {
    throw InputError(where + ": truncated packet (" + std::to_string(bytes.size()) + " bytes)");
  }
  bytes::Reader crc_in(bytes.data() + bytes.size() - 4, 4, where);
  if (crc_in.u32() != crcOf(bytes.data(), bytes.size() - 4)) {
    throw InputError(where + ": packet checksum does not match (corrupt or truncated)");
  }
  bytes::Reader in(bytes.data(), bytes.size() - 4, where);
  in.expectMagic(kMagic, "link packet");
  const std::uint8_t format = in.u8();
  if (format != kFormat) in.fail("packet format " + std::to_string(format) + " is not known");
  Packet packet;
  const std::uint8_t kind = in.u8();
  if (kind > static_cast<std::uint8_t>(PacketKind::kDelta)) {
    in.fail("packet kind " + std::to_string(kind) + " is not known");
  }
  packet.kind = static_cast<PacketKind>(kind);
  packet.seq = in.u64();
  packet.base_seq = in.u64();
  packet.stamp_s = in.f64();
  packet.stream = in.str(kMaxStreamName);
  const std::uint32_t size = in.u32();
  const std::uint8_t* payload = in.raw(size);
  packet.payload.assign(payload, payload + size);
  if (!in.atEnd()) in.fail("bytes after the payload");
  if (packet.seq == 0) in.fail("seq 0 is not a packet's");
  if (packet.kind == PacketKind::kDelta && (packet.base_seq == 0 || packet.base_seq >= packet.seq)) {
    in.fail("a delta's base must be an earlier packet");
  }
  return packet;
}

OutboundQueue::OutboundQueue(Options options) : options_(std::move(options)) {
  if (options_.directory.empty()) return;
  const fs::path dir(options_.directory);
  std::error_code error;
  fs::create_directories(dir, error);
  if (error || !fs::is_directory(dir)) {
    throw InputError(options_.directory + ": cannot make the link queue folder" +
                     (error ? ": " + error.message() : std::string()));
  }
  const fs::path next_file = dir / kNextSeqFile;
  if (fs::exists(next_file)) {
    std::ifstream in(next_file);
    std::uint64_t next = 0;
    if (in >> next && next > 0) {
      next_seq_ = next;
    } else {
      load_problems_.push_back(next_file.string() + ": not a seq number; continuing after the packets held");
    }
  }
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() == kPacketSuffix) files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  for (const fs::path& file : files) {
    // The name gives the seq even when the file cannot be read: it is never handed out again.
    try {
      next_seq_ = std::max<std::uint64_t>(next_seq_, std::stoull(file.stem().string()) + 1);
    } catch (const std::exception&) {
      load_problems_.push_back(file.string() + ": not a queue file's name (skipped)");
      continue;
    }
    try {
      Packet packet = parsePacket(readFile(file), file.string());
      if (fileOf(packet.seq) != file.string()) {
        throw InputError(file.string() + ": holds packet " + std::to_string(packet.seq));
      }
      next_seq_ = std::max(next_seq_, packet.seq + 1);
      Entry entry;
      entry.bytes = wireSize(packet);
      bytes_waiting_ += entry.bytes;
      stream_bytes_[packet.stream] += entry.bytes;
      waiting_.emplace(packet.seq, Entry{std::move(packet), std::nullopt, entry.bytes, 0});
    } catch (const InputError& e) {
      load_problems_.push_back(std::string(e.what()) + " (skipped)");
    }
  }
}

std::string OutboundQueue::fileOf(std::uint64_t seq) const {
  char name[32];
  std::snprintf(name, sizeof name, "%020llu", static_cast<unsigned long long>(seq));
  return (fs::path(options_.directory) / (std::string(name) + kPacketSuffix)).string();
}

void OutboundQueue::persistNextSeq() {
  if (options_.directory.empty()) return;
  const std::string text = std::to_string(next_seq_) + "\n";
  writeAtomically(fs::path(options_.directory) / kNextSeqFile,
                  std::vector<std::uint8_t>(text.begin(), text.end()));
}

void OutboundQueue::erase(std::map<std::uint64_t, Entry>::iterator it) {
  bytes_waiting_ -= it->second.bytes;
  stream_bytes_[it->second.packet.stream] -= it->second.bytes;
  if (!options_.directory.empty()) {
    std::error_code ignored;  // a file already gone is what we wanted
    fs::remove(fileOf(it->first), ignored);
  }
  waiting_.erase(it);
}

std::uint64_t OutboundQueue::push(PacketKind kind, const std::string& stream,
                                  std::uint64_t base_seq, double stamp_s,
                                  std::vector<std::uint8_t> payload) {
  Packet packet;
  packet.seq = next_seq_++;
  packet.kind = kind;
  packet.base_seq = kind == PacketKind::kDelta ? base_seq : 0;
  packet.stream = stream;
  packet.stamp_s = stamp_s;
  packet.payload = std::move(payload);
  if (!options_.directory.empty()) {
    // A disk that fails (full, gone) must not stop a robot mapping: the packet stays queued in
    // memory, and the failure is counted and kept for the node to report.
    try {
      writeAtomically(fileOf(packet.seq), serializePacket(packet));
      // The seq counter on disk need only be ahead once the files that prove it are gone
      // (acknowledge writes it), but the first packet of a fresh folder writes it too.
      if (packet.seq == 1) persistNextSeq();
    } catch (const InputError& e) {
      ++stats_.not_persisted;
      last_persist_error_ = e.what();
    }
  }
  if (kind == PacketKind::kSnapshot) {
    for (auto it = waiting_.begin(); it != waiting_.end();) {
      if (it->second.packet.stream == stream) {
        ++stats_.superseded;
        erase(it++);
      } else {
        ++it;
      }
    }
  }
  const std::size_t bytes = wireSize(packet);
  bytes_waiting_ += bytes;
  stream_bytes_[stream] += bytes;
  const std::uint64_t seq = packet.seq;
  waiting_.emplace(seq, Entry{std::move(packet), std::nullopt, bytes, 0});
  for (auto it = waiting_.begin(); bytes_waiting_ > options_.max_bytes && it != waiting_.end();) {
    if (it->second.packet.kind == PacketKind::kStandalone && it->first != seq) {
      ++stats_.dropped_full;
      erase(it++);
    } else {
      ++it;
    }
  }
  return seq;
}

std::vector<const Packet*> OutboundQueue::due(double now_s) {
  std::vector<const Packet*> out;
  for (auto& [seq, entry] : waiting_) {
    if (entry.sent_at_s) {
      const double interval = std::min(options_.max_resend_after_s,
                                       std::ldexp(options_.resend_after_s, std::min(entry.sends, 20) - 1));
      if (now_s - *entry.sent_at_s < interval) continue;
      ++stats_.resent;
    }
    entry.sent_at_s = now_s;
    ++entry.sends;
    ++stats_.packets_sent;
    stats_.bytes_sent += entry.bytes;
    out.push_back(&entry.packet);
  }
  return out;
}

void OutboundQueue::resendAll() {
  for (auto& [seq, entry] : waiting_) {
    entry.sent_at_s.reset();
    entry.sends = 0;
  }
}

void OutboundQueue::acknowledge(const Ack& ack) {
  const std::size_t before = waiting_.size();
  for (auto it = waiting_.begin(); it != waiting_.end() && it->first <= ack.through;) erase(it++);
  for (const std::uint64_t seq : ack.also) {
    const auto it = waiting_.find(seq);
    if (it != waiting_.end()) erase(it);
  }
  stats_.acknowledged += before - waiting_.size();
  if (before != waiting_.size()) {
    try {
      persistNextSeq();
    } catch (const InputError& e) {
      ++stats_.not_persisted;
      last_persist_error_ = e.what();
    }
  }
}

std::size_t OutboundQueue::bytesWaiting(const std::string& stream) const {
  const auto it = stream_bytes_.find(stream);
  return it == stream_bytes_.end() ? 0 : it->second;
}

void InboundStreams::markReceived(std::uint64_t seq) {
  above_.insert(seq);
  while (!above_.empty() && *above_.begin() == through_ + 1) {
    through_ = *above_.begin();
    above_.erase(above_.begin());
  }
}

std::vector<Packet> InboundStreams::receive(Packet packet) {
  ++stats_.received;
  std::vector<Packet> ready;
  if (packet.seq <= through_ || above_.count(packet.seq) != 0) {
    ++stats_.duplicates;
    return ready;
  }
  markReceived(packet.seq);
  const std::string stream = packet.stream;
  std::uint64_t& applied = applied_[stream];
  auto& held = held_[stream];
  switch (packet.kind) {
    case PacketKind::kStandalone:
      ready.push_back(std::move(packet));
      break;
    case PacketKind::kSnapshot:
      if (packet.seq < applied) {
        ++stats_.stale;
        return ready;
      }
      applied = packet.seq;
      ready.push_back(std::move(packet));
      stats_.stale += std::distance(held.begin(), held.lower_bound(applied));
      held.erase(held.begin(), held.lower_bound(applied));
      break;
    case PacketKind::kDelta:
      if (packet.base_seq < applied || packet.seq < applied) {
        ++stats_.stale;
        return ready;
      }
      if (packet.base_seq > applied) {
        held.emplace(packet.base_seq, std::move(packet));
        return ready;
      }
      applied = packet.seq;
      ready.push_back(std::move(packet));
      break;
  }
  // Deltas held back for the packet just applied.
  for (auto it = held.find(applied); it != held.end(); it = held.find(applied)) {
    applied = it->second.seq;
    ready.push_back(std::move(it->second));
    held.erase(it);
  }
  stats_.applied += ready.size();
  return ready;
}

Ack InboundStreams::ack() const {
  Ack ack;
  ack.through = through_;
  ack.also.assign(above_.begin(), above_.end());
  return ack;
}

std::size_t InboundStreams::heldBack() const {
  std::size_t n = 0;
  for (const auto& [stream, held] : held_) n += held.size();
  return n;
}

std::uint64_t InboundStreams::appliedSeq(const std::string& stream) const {
  const auto it = applied_.find(stream);
  return it == applied_.end() ? 0 : it->second;
}

void writeLinkFigures(bytes::Writer& out, const LinkFigures& f) {
  out.u64(f.robot_bytes_sent);
  out.u64(f.bytes_received);
  out.u64(f.packets_resent);
  out.u64(f.duplicates);
  out.u64(f.raw_sensor_bytes);
  out.u32(f.queued_at_end);
  out.f64(f.first_stamp_s);
  out.f64(f.last_stamp_s);
}

LinkFigures readLinkFigures(bytes::Reader& in) {
  LinkFigures f;
  f.robot_bytes_sent = in.u64();
  f.bytes_received = in.u64();
  f.packets_resent = in.u64();
  f.duplicates = in.u64();
  f.raw_sensor_bytes = in.u64();
  f.queued_at_end = in.u32();
  f.first_stamp_s = in.f64();
  f.last_stamp_s = in.f64();
  return f;
}

namespace {
constexpr char kStreamsMagic[4] = {'M', 'L', 'I', 'S'};
constexpr std::uint32_t kStreamsFormat = 1;
}  // namespace

void InboundStreams::saveState(bytes::Writer& out) const {
  out.header(kStreamsMagic, kStreamsFormat);
  out.u64(through_);
  out.u64(above_.size());
  for (const std::uint64_t seq : above_) out.u64(seq);
  out.u64(applied_.size());
  for (const auto& [stream, seq] : applied_) {
    out.str(stream);
    out.u64(seq);
  }
  std::size_t held = 0;
  for (const auto& [stream, deltas] : held_) held += deltas.size();
  out.u64(held);
  for (const auto& [stream, deltas] : held_) {
    for (const auto& [base, packet] : deltas) {
      const std::vector<std::uint8_t> wire = serializePacket(packet);
      out.u32(static_cast<std::uint32_t>(wire.size()));
      out.raw(wire.data(), wire.size());
    }
  }
  out.u64(stats_.received);
  out.u64(stats_.duplicates);
  out.u64(stats_.stale);
  out.u64(stats_.applied);
}

void InboundStreams::loadState(bytes::Reader& in) {
  in.expectHeader(kStreamsMagic, kStreamsFormat, "link receiver state");
  const auto count = [&in](std::size_t item_bytes, const char* what) {
    const std::uint64_t n = in.u64();
    if (n > in.left() / item_bytes) in.fail(std::to_string(n) + " " + what + " cannot fit");
    return static_cast<std::size_t>(n);
  };
  InboundStreams state;
  state.through_ = in.u64();
  for (std::size_t i = count(8, "seqs"); i > 0; --i) {
    const std::uint64_t seq = in.u64();
    if (seq <= state.through_ + 1) in.fail("a received seq at or below the cumulative ack");
    state.above_.insert(seq);
  }
  for (std::size_t i = count(12, "streams"); i > 0; --i) {
    std::string stream = in.str(kMaxStreamName);
    state.applied_[stream] = in.u64();
  }
  for (std::size_t i = count(4, "held packets"); i > 0; --i) {
    const std::uint32_t size = in.u32();
    const std::uint8_t* p = in.raw(size);
    Packet packet = parsePacket(std::vector<std::uint8_t>(p, p + size), "a held packet");
    if (packet.kind != PacketKind::kDelta) in.fail("a held packet that is not a delta");
    const std::string stream = packet.stream;
    const std::uint64_t base = packet.base_seq;
    state.held_[stream].emplace(base, std::move(packet));
  }
  state.stats_.received = in.u64();
  state.stats_.duplicates = in.u64();
  state.stats_.stale = in.u64();
  state.stats_.applied = in.u64();
  *this = std::move(state);
}

}  // namespace mlm::link
