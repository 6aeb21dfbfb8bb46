// Every message a node takes in since its last checkpoint, in the order it took them in, so
// that a node restarted from the checkpoint replays them and goes on as the one that died
// would have: the checkpoint holds the state, the journal the inputs after it.
#pragma once

#include "multilevel_mapping/common/checkpoint_file.hpp"
#include "multilevel_mapping/ros/message_bytes.hpp"

#include <boost/function.hpp>
#include <boost/shared_ptr.hpp>

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>

namespace mlm::ros_journal {

class InputJournal {
 public:
  /// The callback to subscribe `topic` with: once the journal is open, each message is appended
  /// to it (flushed to the operating system) before `handle` sees it, so that whatever the node
  /// acknowledges is in the journal. Topics are journaled by name: one wrap per name.
  template <typename Message>
  boost::function<void(const boost::shared_ptr<const Message>&)> wrap(
      const std::string& topic, std::function<void(const boost::shared_ptr<const Message>&)> handle) {
    replayers_[topic] = [handle, topic](const std::uint8_t* data, std::size_t size, const std::string& where) {
      handle(boost::shared_ptr<const Message>(
          new Message(ros_bytes::deserialize<Message>(data, size, where + " (" + topic + ")"))));
    };
    return [this, handle, topic](const boost::shared_ptr<const Message>& msg) {
      if (journal_.isOpen()) append(topic, ros_bytes::serialize(*msg));
      handle(msg);
    };
  }

  /// Replays the journal at `path` through the wrapped handlers, oldest first, then appends to
  /// it. Returns how many messages were replayed. A torn last record (the node died while
  /// writing it) is dropped with the warning put in `*problem`; a record of a topic not wrapped
  /// or whose bytes are not its message is skipped and named there too. With `generation`
  /// (the checkpoint's), a journal started by clear() for another one is not replayed: the node
  /// died after writing a checkpoint and before emptying the journal, which the checkpoint then
  /// holds already. Throws InputError when the file is not a journal or cannot be opened.
  std::size_t open(const std::string& path, std::string* problem,
                   std::optional<std::uint64_t> generation = std::nullopt);
  /// Empties the journal: checkpoint `generation` now holds what it had.
  void clear(std::uint64_t generation = 0);
  /// True while open() replays: the handlers may skip what only a live message needs.
  bool replaying() const { return replaying_; }

 private:
  void append(const std::string& topic, const std::vector<std::uint8_t>& bytes);

  using Replayer = std::function<void(const std::uint8_t*, std::size_t, const std::string&)>;
  std::map<std::string, Replayer> replayers_;
  checkpoint::Journal journal_;
  bool replaying_ = false;
  std::uint64_t failures_ = 0;  // messages not appended (a full disk, say), taken in all the same
};

}  // namespace mlm::ros_journal
