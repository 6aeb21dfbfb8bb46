#include "multilevel_mapping/common/map_io.hpp"

#include "multilevel_mapping/common/errors.hpp"
#include "test_helpers.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <random>
#include <string>

namespace mlm {
namespace {

namespace fs = std::filesystem;

class MapIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("mlm_map_io_test_" + std::string(info->name()) + "_" +
            std::to_string(std::random_device{}()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  std::string writeFile(const std::string& name, const std::string& content) const {
    std::ofstream file(path(name), std::ios::binary);
    file << content;
    return path(name);
  }

  std::string readFile(const std::string& name) const {
    std::ifstream file(path(name), std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  }

  // A YAML for `image` with extra lines appended.
  std::string writeYaml(const std::string& name, const std::string& image,
                        const std::string& extra = "") const {
    return writeFile(name, "image: " + image + "\nresolution: 0.1\norigin: [1.0, 2.0, 0.5]\n" +
                               extra);
  }

  fs::path dir_;
};

using test::has;
using test::inputErrorOf;

std::string pgmP5(int width, int height, const std::string& pixels) {
  return "P5\n" + std::to_string(width) + " " + std::to_string(height) + "\n255\n" + pixels;
}

TEST_F(MapIoTest, RoundTripKeepsGeometryAndEveryCellState) {
  const LogOddsModel model;
  OccupancyGrid grid(0.05, 7, 5, makePose2(1.5, -2.25, 0.3));
  for (int y = 0; y < grid.height(); ++y) {
    for (int x = 0; x < grid.width(); ++x) {
      const float values[] = {model.clamp_max, model.clamp_min, 0.0f, 0.3f, -1.9f, 1.0f};
      grid.setLogOdds(CellIndex(x, y), values[(3 * x + y) % 6]);
    }
  }
  writeMap(grid, path("level_0.yaml"));
  const LoadedMap loaded = readMap(path("level_0.yaml"));

  EXPECT_EQ(loaded.metadata.image, "level_0.pgm");
  EXPECT_EQ(loaded.metadata.mode, "trinary");
  ASSERT_EQ(loaded.grid.width(), 7);
  ASSERT_EQ(loaded.grid.height(), 5);
  EXPECT_EQ(loaded.grid.resolution(), 0.05);
  EXPECT_EQ(loaded.grid.origin().translation().x(), 1.5);
  EXPECT_EQ(loaded.grid.origin().translation().y(), -2.25);
  EXPECT_NEAR(yawOf(loaded.grid.origin()), 0.3, 1e-12);
  for (int y = 0; y < grid.height(); ++y) {
    for (int x = 0; x < grid.width(); ++x) {
      EXPECT_EQ(loaded.grid.state(CellIndex(x, y)), grid.state(CellIndex(x, y)))
          << "cell " << x << ", " << y;
    }
  }
}

TEST_F(MapIoTest, GridRowZeroLandsInTheLastPgmRow) {
  const LogOddsModel model;
  OccupancyGrid grid(0.1, 3, 4, Pose2::Identity());
  for (float& cell : grid.cells()) cell = model.clamp_min;
  grid.setLogOdds(CellIndex(1, 0), model.clamp_max);
  grid.setLogOdds(CellIndex(2, 3), 0.0f);
  writeMap(grid, path("flip.yaml"));

  const std::string pgm = readFile("flip.pgm");
  ASSERT_GE(pgm.size(), 12u);
  EXPECT_EQ(pgm.substr(0, 3), "P5\n");
  const std::string pixels = pgm.substr(pgm.size() - 12);
  EXPECT_EQ(pixels, std::string("\xfe\xfe\xcd"  // top row = grid row 3, unknown at column 2
                                "\xfe\xfe\xfe"
                                "\xfe\xfe\xfe"
                                "\xfe\x00\xfe",  // bottom row = grid row 0, occupied at column 1
                                12));
  const std::string yaml = readFile("flip.yaml");
  EXPECT_TRUE(has(yaml, "image: flip.pgm\n")) << yaml;
  EXPECT_TRUE(has(yaml, "negate: 0\n")) << yaml;
  EXPECT_TRUE(has(yaml, "mode: trinary\n")) << yaml;
}

TEST_F(MapIoTest, FileNameNeedingQuotesRoundTrips) {
  OccupancyGrid grid(0.05, 2, 1, Pose2::Identity());
  grid.setLogOdds(CellIndex(0, 0), LogOddsModel{}.clamp_max);
  writeMap(grid, path("level #1: ground.yaml"));
  const LoadedMap loaded = readMap(path("level #1: ground.yaml"));
  EXPECT_EQ(loaded.metadata.image, "level #1: ground.pgm");
  EXPECT_EQ(loaded.grid.state(CellIndex(0, 0)), CellState::kOccupied);
  EXPECT_EQ(loaded.grid.state(CellIndex(1, 0)), CellState::kUnknown);
}

TEST_F(MapIoTest, NegateMakesWhiteOccupied) {
  writeFile("n.pgm", pgmP5(2, 1, std::string("\x00\xff", 2)));
  const LoadedMap loaded = readMap(writeYaml("n.yaml", "n.pgm", "negate: 1\n"));
  EXPECT_TRUE(loaded.metadata.negate);
  EXPECT_EQ(loaded.grid.state(CellIndex(0, 0)), CellState::kFree);
  EXPECT_EQ(loaded.grid.state(CellIndex(1, 0)), CellState::kOccupied);
  EXPECT_NEAR(yawOf(loaded.grid.origin()), 0.5, 1e-12);
  EXPECT_EQ(loaded.grid.origin().translation(), Vector2(1.0, 2.0));
}

TEST_F(MapIoTest, ScaleModeKeepsIntermediateProbabilities) {
  const LogOddsModel model;
  writeFile("s.pgm", pgmP5(3, 1, std::string("\x00\xfe\x80", 3)));
  const LoadedMap scale = readMap(writeYaml("s.yaml", "s.pgm", "mode: scale\n"));
  EXPECT_EQ(scale.grid.logOdds(CellIndex(0, 0)), model.clamp_max);
  EXPECT_EQ(scale.grid.logOdds(CellIndex(1, 0)), model.clamp_min);
  EXPECT_EQ(scale.grid.logOdds(CellIndex(2, 0)), logOddsFromProbability((255 - 128) / 255.0));

  const LoadedMap trinary = readMap(writeYaml("t.yaml", "s.pgm"));
  EXPECT_EQ(trinary.grid.logOdds(CellIndex(2, 0)), 0.0f);
}

TEST_F(MapIoTest, RawModeReadsPercent) {
  const LogOddsModel model;
  // Values 0, 100, 50, 30, 101, 255.
  writeFile("r.pgm", pgmP5(6, 1, std::string("\x00\x64\x32\x1e\x65\xff", 6)));
  const LoadedMap raw = readMap(writeYaml("r.yaml", "r.pgm", "mode: raw\n"));
  EXPECT_EQ(raw.grid.logOdds(CellIndex(0, 0)), model.clamp_min);
  EXPECT_EQ(raw.grid.logOdds(CellIndex(1, 0)), model.clamp_max);
  EXPECT_EQ(raw.grid.logOdds(CellIndex(2, 0)), logOddsFromProbability(0.5));
  EXPECT_EQ(raw.grid.logOdds(CellIndex(3, 0)), logOddsFromProbability(0.3));
  EXPECT_EQ(raw.grid.logOdds(CellIndex(4, 0)), 0.0f);
  EXPECT_EQ(raw.grid.logOdds(CellIndex(5, 0)), 0.0f);
}

TEST_F(MapIoTest, HeaderCommentsAreSkipped) {
  writeFile("c.pgm", "P5\n# CREATOR: someone\n2 # width\n# height next\n1\n255\n" +
                         std::string("\x00\xfe", 2));
  const LoadedMap loaded = readMap(writeYaml("c.yaml", "c.pgm"));
  ASSERT_EQ(loaded.grid.width(), 2);
  EXPECT_EQ(loaded.grid.state(CellIndex(0, 0)), CellState::kOccupied);
  EXPECT_EQ(loaded.grid.state(CellIndex(1, 0)), CellState::kFree);
}

TEST_F(MapIoTest, AsciiPgmIsReadWithRowsFlipped) {
  writeFile("a.pgm", "P2\n# ascii\n3 2\n255\n0 254 205\n205 0 254\n");
  const LoadedMap loaded = readMap(writeYaml("a.yaml", "a.pgm"));
  ASSERT_EQ(loaded.grid.height(), 2);
  EXPECT_EQ(loaded.grid.state(CellIndex(0, 1)), CellState::kOccupied);
  EXPECT_EQ(loaded.grid.state(CellIndex(1, 1)), CellState::kFree);
  EXPECT_EQ(loaded.grid.state(CellIndex(2, 1)), CellState::kUnknown);
  EXPECT_EQ(loaded.grid.state(CellIndex(0, 0)), CellState::kUnknown);
  EXPECT_EQ(loaded.grid.state(CellIndex(1, 0)), CellState::kOccupied);
  EXPECT_EQ(loaded.grid.state(CellIndex(2, 0)), CellState::kFree);
}

TEST_F(MapIoTest, SmallMaxvalIsRescaled) {
  writeFile("m.pgm", "P2 2 1 1\n0 1\n");
  const LoadedMap loaded = readMap(writeYaml("m.yaml", "m.pgm"));
  EXPECT_EQ(loaded.grid.state(CellIndex(0, 0)), CellState::kOccupied);
  EXPECT_EQ(loaded.grid.state(CellIndex(1, 0)), CellState::kFree);
}

TEST_F(MapIoTest, AbsoluteImagePathIsUsedAsIs) {
  writeFile("abs.pgm", pgmP5(1, 1, "\xfe"));
  fs::create_directories(dir_ / "sub");
  const LoadedMap loaded = readMap(writeYaml("sub/abs.yaml", path("abs.pgm")));
  EXPECT_EQ(loaded.grid.state(CellIndex(0, 0)), CellState::kFree);
}

TEST_F(MapIoTest, MissingImageNamesTheYamlAndTheImage) {
  const std::string yaml = writeYaml("missing.yaml", "nothing_here.pgm");
  const std::string message = inputErrorOf([&] { readMap(yaml); });
  EXPECT_TRUE(has(message, yaml)) << message;
  EXPECT_TRUE(has(message, "nothing_here.pgm")) << message;
}

TEST_F(MapIoTest, TruncatedPgmIsReported) {
  writeFile("trunc.pgm", "P5\n4 4\n255\n" + std::string(10, '\xfe'));
  const std::string message = inputErrorOf([&] { readMap(writeYaml("trunc.yaml", "trunc.pgm")); });
  EXPECT_TRUE(has(message, path("trunc.pgm"))) << message;
  EXPECT_TRUE(has(message, "truncated")) << message;
}

TEST_F(MapIoTest, UnknownYamlKeyNamesTheKeyAndTheFile) {
  writeFile("k.pgm", pgmP5(1, 1, "\xfe"));
  const std::string yaml = writeYaml("k.yaml", "k.pgm", "colour: red\n");
  const std::string message = inputErrorOf([&] { readMap(yaml); });
  EXPECT_TRUE(has(message, yaml)) << message;
  EXPECT_TRUE(has(message, "colour")) << message;
}

TEST_F(MapIoTest, BadMetadataIsRejected) {
  writeFile("b.pgm", pgmP5(1, 1, "\xfe"));
  const std::string inverted =
      inputErrorOf([&] { readMap(writeYaml("i.yaml", "b.pgm", "free_thresh: 0.7\n")); });
  EXPECT_TRUE(has(inverted, path("i.yaml"))) << inverted;
  EXPECT_TRUE(has(inverted, "free_thresh")) << inverted;
  const std::string equal = inputErrorOf(
      [&] { readMap(writeYaml("e.yaml", "b.pgm", "free_thresh: 0.5\noccupied_thresh: 0.5\n")); });
  EXPECT_TRUE(has(equal, "free_thresh")) << equal;
  const std::string range =
      inputErrorOf([&] { readMap(writeYaml("o.yaml", "b.pgm", "occupied_thresh: 1.5\n")); });
  EXPECT_TRUE(has(range, "occupied_thresh")) << range;
  const std::string mode =
      inputErrorOf([&] { readMap(writeYaml("m.yaml", "b.pgm", "mode: fancy\n")); });
  EXPECT_TRUE(has(mode, "mode")) << mode;
  const std::string resolution = inputErrorOf([&] {
    readMap(writeFile("r.yaml", "image: b.pgm\nresolution: 0\norigin: [0, 0, 0]\n"));
  });
  EXPECT_TRUE(has(resolution, "resolution")) << resolution;
  const std::string no_origin =
      inputErrorOf([&] { readMap(writeFile("n.yaml", "image: b.pgm\nresolution: 0.05\n")); });
  EXPECT_TRUE(has(no_origin, "origin")) << no_origin;
  const std::string short_origin = inputErrorOf(
      [&] { readMap(writeFile("s.yaml", "image: b.pgm\nresolution: 0.05\norigin: [0, 0]\n")); });
  EXPECT_TRUE(has(short_origin, "origin")) << short_origin;
}

TEST_F(MapIoTest, PngImageGetsAClearError) {
  writeFile("map.png", std::string("\x89PNG\r\n\x1a\n", 8) + std::string(32, '\0'));
  const std::string message = inputErrorOf([&] { readMap(writeYaml("p.yaml", "map.png")); });
  EXPECT_TRUE(has(message, "map.png")) << message;
  EXPECT_TRUE(has(message, "PNG")) << message;
  EXPECT_TRUE(has(message, "only PGM")) << message;
}

TEST_F(MapIoTest, MalformedHeadersAreInputErrors) {
  const std::string headers[] = {"",
                                 "P5",
                                 "P5\n0 4\n255\n",
                                 "P5\n200000 1\n255\n",
                                 "P5\n1 1\n65535\n",
                                 "P5\n1 1\n0\n ",
                                 "P5\n-1 1\n255\n",
                                 "P5\n1x 1\n255\n",
                                 "P5\n1 1\n255",
                                 "P2\n2 1\n255\n0 300\n",
                                 "P6\n1 1\n255\n",
                                 "P2\n1 1\n16\n17\n",
                                 "hello"};
  int index = 0;
  for (const std::string& header : headers) {
    const std::string name = "h" + std::to_string(index++);
    writeFile(name + ".pgm", header);
    const std::string message =
        inputErrorOf([&] { readMap(writeYaml(name + ".yaml", name + ".pgm")); });
    EXPECT_TRUE(has(message, path(name + ".pgm"))) << "header " << index << ": " << message;
  }
}

// Every prefix of valid files either reads or throws InputError: nothing else, no crash.
TEST_F(MapIoTest, EveryTruncationIsHandled) {
  const std::string files[] = {"P5\n# c\n3 2\n255\n" + std::string("\x00\xfe\xcd\xcd\x00\xfe", 6),
                               "P2\n# c\n3 2\n255\n0 254 205\n205 0 254\n"};
  for (const std::string& full : files) {
    for (std::size_t length = 0; length <= full.size(); ++length) {
      writeFile("cut.pgm", full.substr(0, length));
      try {
        const LoadedMap loaded = readMap(writeYaml("cut.yaml", "cut.pgm"));
        EXPECT_EQ(loaded.grid.width(), 3);
      } catch (const InputError&) {
      }
    }
  }
}

TEST_F(MapIoTest, WriteToAMissingFolderNamesThePath) {
  const OccupancyGrid grid(0.05, 2, 2, Pose2::Identity());
  const std::string yaml = path("no_such_dir/map.yaml");
  const std::string message = inputErrorOf([&] { writeMap(grid, yaml); });
  EXPECT_TRUE(has(message, path("no_such_dir/map"))) << message;
}

}  // namespace
}  // namespace mlm
