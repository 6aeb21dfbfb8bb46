// The base station's input journal: what is taken in once it is open comes back, in the order
// taken in, through the same handlers; a torn tail, a record of a topic no longer taken in and
// a file that is no journal each say what they are and lose nothing before them.
#include "multilevel_mapping/ros/input_journal.hpp"

#include "test_helpers.hpp"

#include <boost/make_shared.hpp>
#include <geometry_msgs/PoseStamped.h>
#include <gtest/gtest.h>
#include <std_msgs/String.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using mlm::ros_journal::InputJournal;
using mlm::test::has;
using mlm::test::inputErrorOf;

std::string freshJournal(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                       ("mlm_input_journal_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return (dir / "inputs.journal").string();
}

// A node's two inputs, each handled by writing down what came.
struct Node {
  InputJournal journal;
  std::vector<std::string> seen;
  boost::function<void(const std_msgs::String::ConstPtr&)> on_text;
  boost::function<void(const geometry_msgs::PoseStamped::ConstPtr&)> on_pose;

  explicit Node(bool with_pose = true) {
    on_text = journal.wrap<std_msgs::String>("/text", [this](const std_msgs::String::ConstPtr& msg) {
      seen.push_back((journal.replaying() ? "replayed " : "") + msg->data);
    });
    if (with_pose) {
      on_pose = journal.wrap<geometry_msgs::PoseStamped>(
          "/pose", [this](const geometry_msgs::PoseStamped::ConstPtr& msg) {
            seen.push_back((journal.replaying() ? "replayed pose " : "pose ") +
                           std::to_string(msg->pose.position.x));
          });
    }
  }
  void text(const std::string& data) {
    std_msgs::String msg;
    msg.data = data;
    on_text(boost::make_shared<const std_msgs::String>(msg));
  }
  void pose(double x) {
    geometry_msgs::PoseStamped msg;
    msg.pose.position.x = x;
    on_pose(boost::make_shared<const geometry_msgs::PoseStamped>(msg));
  }
};

TEST(InputJournal, ARestartedNodeReplaysWhatCameSinceItsCheckpointInOrder) {
  const std::string path = freshJournal("replay");
  {
    Node node;
    node.text("before the journal");  // handled, not journaled: the checkpoint holds it
    std::string problem = "unset";
    EXPECT_EQ(node.journal.open(path, &problem), 0u);
    EXPECT_EQ(problem, "");
    node.text("a");
    node.pose(1.5);
    node.text("b");
    EXPECT_EQ(node.seen, (std::vector<std::string>{"before the journal", "a", "pose 1.500000", "b"}));
  }
  Node restarted;
  std::string problem;
  EXPECT_EQ(restarted.journal.open(path, &problem), 3u);
  EXPECT_EQ(problem, "");
  EXPECT_FALSE(restarted.journal.replaying());
  restarted.text("c");  // appended after what was replayed
  EXPECT_EQ(restarted.seen,
            (std::vector<std::string>{"replayed a", "replayed pose 1.500000", "replayed b", "c"}));

  restarted.journal.clear();  // a checkpoint took it all in
  Node after_checkpoint;
  EXPECT_EQ(after_checkpoint.journal.open(path, &problem), 0u);
  EXPECT_TRUE(after_checkpoint.seen.empty());
}

TEST(InputJournal, AJournalOfTheCheckpointBeforeTheResumedOneIsNotReplayed) {
  const std::string path = freshJournal("generation");
  {
    Node node;
    node.journal.open(path, nullptr, 4);
    node.journal.clear(4);  // checkpoint 4 holds everything so far
    node.text("after 4");
    // Checkpoint 5 is written, and the node dies before it empties the journal.
  }
  {
    Node restarted;
    std::string problem;
    EXPECT_EQ(restarted.journal.open(path, &problem, 5), 0u);  // checkpoint 5 has "after 4"
    EXPECT_TRUE(has(problem, path + " follows checkpoint 4, not the one resumed (5)")) << problem;
    EXPECT_TRUE(restarted.seen.empty());
    restarted.text("after 5");
  }
  Node again;  // resumed from checkpoint 5 once more: what came after it is replayed
  std::string problem;
  EXPECT_EQ(again.journal.open(path, &problem, 5), 1u);
  EXPECT_EQ(problem, "");
  EXPECT_EQ(again.seen, (std::vector<std::string>{"replayed after 5"}));
}

TEST(InputJournal, ATornLastRecordIsDroppedAndWhatFollowsItIsKept) {
  const std::string path = freshJournal("torn");
  {
    Node node;
    node.journal.open(path, nullptr);
    node.text("kept");
    node.text("torn");
  }
  fs::resize_file(path, fs::file_size(path) - 2);  // died while appending
  {
    Node restarted;
    std::string problem;
    EXPECT_EQ(restarted.journal.open(path, &problem), 1u);
    EXPECT_TRUE(has(problem, path)) << problem;
    EXPECT_TRUE(has(problem, "dropped")) << problem;
    restarted.text("new");
  }
  Node again;
  std::string problem;
  EXPECT_EQ(again.journal.open(path, &problem), 2u);
  EXPECT_EQ(problem, "");
  EXPECT_EQ(again.seen, (std::vector<std::string>{"replayed kept", "replayed new"}));
}

TEST(InputJournal, ARecordOfATopicNoLongerTakenInIsSkippedByName) {
  const std::string path = freshJournal("unknown_topic");
  {
    Node node;
    node.journal.open(path, nullptr);
    node.pose(2.0);
    node.text("x");
  }
  Node without_pose(false);
  std::string problem;
  EXPECT_EQ(without_pose.journal.open(path, &problem), 1u);
  EXPECT_TRUE(has(problem, "record 1: topic /pose is not taken in")) << problem;
  EXPECT_EQ(without_pose.seen, (std::vector<std::string>{"replayed x"}));
}

TEST(InputJournal, AFileThatIsNoJournalIsAnInputErrorNamingIt) {
  const std::string path = freshJournal("not_a_journal");
  std::ofstream(path) << "this is a text file, not a journal\n";
  Node node;
  const std::string error = inputErrorOf([&] { node.journal.open(path, nullptr); });
  EXPECT_TRUE(has(error, path)) << error;
  EXPECT_TRUE(node.seen.empty());
}

}  // namespace
