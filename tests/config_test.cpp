#include "multilevel_mapping/common/config.hpp"

#include "multilevel_mapping/common/errors.hpp"
#include "test_helpers.hpp"

#include <gtest/gtest.h>

#include <array>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <vector>

namespace mlm {
namespace {

namespace fs = std::filesystem;

using test::has;
using test::inputErrorOf;

struct Settings {
  double range_m = 30.0;
  int beams = 360;
  unsigned seed = 7;
  bool enabled = true;
  std::string name = "default";
  std::vector<double> weights = {1.0};
};

TEST(ConfigTest, DefaultsAreKeptWhenKeysAreAbsent) {
  ConfigReader reader = ConfigReader::fromString("range_m: 12.5\nname: lidar\n", "f.yaml");
  Settings settings;
  reader.get("range_m", settings.range_m);
  reader.get("beams", settings.beams);
  reader.get("seed", settings.seed);
  reader.get("enabled", settings.enabled);
  reader.get("name", settings.name);
  reader.get("weights", settings.weights);
  reader.rejectUnknownKeys();
  EXPECT_EQ(settings.range_m, 12.5);
  EXPECT_EQ(settings.beams, 360);
  EXPECT_EQ(settings.seed, 7u);
  EXPECT_TRUE(settings.enabled);
  EXPECT_EQ(settings.name, "lidar");
  EXPECT_EQ(settings.weights, std::vector<double>{1.0});
}

TEST(ConfigTest, EmptyTextKeepsEveryDefault) {
  ConfigReader reader = ConfigReader::fromString("", "f.yaml");
  double value = 3.0;
  reader.get("value", value);
  reader.rejectUnknownKeys();
  EXPECT_EQ(value, 3.0);
}

TEST(ConfigTest, TypeErrorsNameKeyAndFile) {
  ConfigReader reader = ConfigReader::fromString(
      "range_m: far\nbeams: 1.5\nseed: -3\nenabled: maybe\nweights: 4\nname: [a]\n", "f.yaml");
  Settings settings;
  EXPECT_EQ(inputErrorOf([&] { reader.get("range_m", settings.range_m); }),
            "f.yaml: range_m: expected a number");
  EXPECT_EQ(inputErrorOf([&] { reader.get("beams", settings.beams); }),
            "f.yaml: beams: expected an integer");
  EXPECT_EQ(inputErrorOf([&] { reader.get("seed", settings.seed); }),
            "f.yaml: seed: expected a non-negative integer");
  EXPECT_EQ(inputErrorOf([&] { reader.get("enabled", settings.enabled); }),
            "f.yaml: enabled: expected true or false");
  EXPECT_EQ(inputErrorOf([&] { reader.get("weights", settings.weights); }),
            "f.yaml: weights: expected a list of numbers");
  EXPECT_EQ(inputErrorOf([&] { reader.get("name", settings.name); }),
            "f.yaml: name: expected a string");
}

TEST(ConfigTest, UnknownKeyIsRejectedNamingKeyAndFile) {
  const fs::path dir = fs::temp_directory_path() /
                       ("mlm_config_test_" + std::to_string(std::random_device{}()));
  fs::create_directories(dir);
  const std::string file = (dir / "follower.yaml").string();
  std::ofstream(file) << "range_m: 10\nrange: 12\n";
  ConfigReader reader = ConfigReader::fromFile(file);
  double range_m = 0.0;
  reader.get("range_m", range_m);
  EXPECT_EQ(inputErrorOf([&] { reader.rejectUnknownKeys(); }), file + ": range: unknown key");
  fs::remove_all(dir);
}

// Found by fuzz_world: a null, tagged or list key used to escape as a yaml-cpp exception.
TEST(ConfigTest, AKeyThatIsNotAPlainNameIsRejectedWithItsLine) {
  for (const char* text : {"range_m: 1\n: 2\n", "range_m: 1\n? [a, b]\n: 2\n",
                           "range_m: 1\n~: 2\n"}) {
    ConfigReader reader = ConfigReader::fromString(text, "f.yaml");
    double range_m = 0.0;
    reader.get("range_m", range_m);
    EXPECT_EQ(inputErrorOf([&] { reader.rejectUnknownKeys(); }),
              "f.yaml: line 2: a key must be a plain name")
        << text;
  }
}

TEST(ConfigTest, FileErrorsNameTheFile) {
  const fs::path dir = fs::temp_directory_path() /
                       ("mlm_config_test_" + std::to_string(std::random_device{}()));
  fs::create_directories(dir);
  const std::string missing = (dir / "missing.yaml").string();
  EXPECT_EQ(inputErrorOf([&] { ConfigReader::fromFile(missing); }),
            missing + ": cannot open the file");
  const std::string broken = (dir / "broken.yaml").string();
  std::ofstream(broken) << "a: 1\nb: [1, 2\n";
  const std::string message = inputErrorOf([&] { ConfigReader::fromFile(broken); });
  EXPECT_TRUE(has(message, broken + ": line ")) << message;
  const std::string scalar = (dir / "scalar.yaml").string();
  std::ofstream(scalar) << "just text\n";
  EXPECT_EQ(inputErrorOf([&] { ConfigReader::fromFile(scalar); }),
            scalar + ": expected a mapping of keys");
  fs::remove_all(dir);
}

TEST(ConfigTest, NestedPathsAppearInMessages) {
  ConfigReader reader = ConfigReader::fromString(
      "ramps:\n"
      "  - {width_m: 1.0}\n"
      "  - {width_m: wide, extra: 1}\n"
      "grid:\n"
      "  resolution_m: 0.05\n"
      "  size: 3\n",
      "f.yaml");
  ConfigReader ramps = reader.child("ramps");
  ASSERT_TRUE(ramps.isSequence());
  ASSERT_EQ(ramps.size(), 2u);
  EXPECT_EQ(ramps.where(), "f.yaml: ramps");

  ConfigReader first = ramps.element(0);
  double width_m = 0.0;
  first.get("width_m", width_m);
  first.rejectUnknownKeys();
  EXPECT_EQ(width_m, 1.0);

  ConfigReader second = ramps.element(1);
  EXPECT_EQ(inputErrorOf([&] { second.get("width_m", width_m); }),
            "f.yaml: ramps[1]: width_m: expected a number");
  EXPECT_EQ(inputErrorOf([&] { second.rejectUnknownKeys(); }),
            "f.yaml: ramps[1]: extra: unknown key");
  EXPECT_EQ(inputErrorOf([&] { ramps.element(2); }), "f.yaml: ramps: no element 2");

  ConfigReader grid = reader.child("grid");
  double resolution_m = 0.0;
  grid.get("resolution_m", resolution_m);
  EXPECT_EQ(inputErrorOf([&] { grid.rejectUnknownKeys(); }), "f.yaml: grid: size: unknown key");
  EXPECT_EQ(inputErrorOf([&] { reader.child("levels"); }),
            "f.yaml: levels: required section is missing");
  // child() marks the sections as known.
  reader.rejectUnknownKeys();
}

TEST(ConfigTest, GetPointsAndArrays) {
  ConfigReader reader = ConfigReader::fromString(
      "polygon: [[0, 0], [2, 0], [2, 1.5]]\n"
      "bad: [[0, 0], [1]]\n"
      "start: [1, 2, 3]\n"
      "short: [1, 2]\n",
      "f.yaml");
  const std::vector<std::vector<double>> polygon = reader.getPoints("polygon", 2);
  ASSERT_EQ(polygon.size(), 3u);
  EXPECT_EQ(polygon[2], (std::vector<double>{2.0, 1.5}));
  EXPECT_TRUE(reader.getPoints("absent", 2).empty());
  EXPECT_EQ(inputErrorOf([&] { reader.getPoints("bad", 2); }),
            "f.yaml: bad[1]: expected a point of 2 numbers");

  std::array<double, 3> start{};
  reader.getArray("start", start);
  EXPECT_EQ(start, (std::array<double, 3>{1.0, 2.0, 3.0}));
  EXPECT_EQ(inputErrorOf([&] { reader.getArray("short", start); }),
            "f.yaml: short: expected a list of 3 numbers");
}

TEST(ConfigTest, RequireThrowsWhenMissing) {
  ConfigReader reader = ConfigReader::fromString("present: 2\n", "f.yaml");
  int present = 0;
  reader.require("present", present);
  EXPECT_EQ(present, 2);
  double absent = 0.0;
  EXPECT_EQ(inputErrorOf([&] { reader.require("absent", absent); }),
            "f.yaml: absent: required key is missing");
  // A null value counts as missing.
  ConfigReader with_null = ConfigReader::fromString("value: ~\n", "f.yaml");
  EXPECT_EQ(inputErrorOf([&] { with_null.require("value", absent); }),
            "f.yaml: value: required key is missing");
}

TEST(ConfigReader, TellsScalarsFromListsAndMappings) {
  const ConfigReader reader =
      ConfigReader::fromString("a: cmd_vel\nb: [1, 2]\nc: {d: 1}\ne: 3", "f.yaml");
  EXPECT_TRUE(reader.isScalar("a"));
  EXPECT_TRUE(reader.isScalar("e"));
  EXPECT_FALSE(reader.isScalar("b"));
  EXPECT_FALSE(reader.isScalar("c"));
  EXPECT_FALSE(reader.isScalar("missing"));
}

TEST(ConfigReader, GetSectionLoadsANestedStructOnlyWhenPresent) {
  struct Limits {
    double max_m = 1.0;
  };
  const auto load = [](ConfigReader& section, Limits& limits) {
    section.get("max_m", limits.max_m);
    section.rejectUnknownKeys();
  };
  ConfigReader reader = ConfigReader::fromString("limits: {max_m: 2.5}\n", "c.yaml");
  Limits present, absent;
  reader.getSection("limits", present, load);
  reader.getSection("other", absent, load);
  reader.rejectUnknownKeys();  // the section counts as known
  EXPECT_DOUBLE_EQ(present.max_m, 2.5);
  EXPECT_DOUBLE_EQ(absent.max_m, 1.0);
  ConfigReader typo = ConfigReader::fromString("limits: {max: 2.5}\n", "c.yaml");
  Limits unused;
  EXPECT_TRUE(test::has(test::inputErrorOf([&] { typo.getSection("limits", unused, load); }),
                        "max"));
}

}  // namespace
}  // namespace mlm
