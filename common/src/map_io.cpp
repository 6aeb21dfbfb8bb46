#include "multilevel_mapping/common/map_io.hpp"

#include "multilevel_mapping/common/config.hpp"
#include "multilevel_mapping/common/errors.hpp"
#include "pgm.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <locale>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace mlm {
namespace {

namespace fs = std::filesystem;

// Shortest decimal form that reads back to the same double (std::to_chars for doubles is not in
// the GCC 9 of ROS Noetic).
std::string formatDouble(double value) {
  std::string text;
  for (int precision = 15; precision <= 17; ++precision) {
    std::ostringstream out;
    out.imbue(std::locale::classic());
    out.precision(precision);
    out << value;
    text = out.str();
    std::istringstream in(text);
    in.imbue(std::locale::classic());
    double parsed = 0.0;
    if (in >> parsed && parsed == value) break;
  }
  return text;
}

// Plain YAML scalar when safe, double-quoted otherwise.
std::string yamlString(const std::string& text) {
  bool plain = !text.empty();
  for (const char c : text) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '_' && c != '-' &&
        c != '/') {
      plain = false;
    }
  }
  if (plain) return text;
  std::string quoted = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') quoted += '\\';
    quoted += c;
  }
  return quoted + "\"";
}

MapMetadata readMetadata(const std::string& yaml_path) {
  ConfigReader reader = ConfigReader::fromFile(yaml_path);
  MapMetadata metadata;
  reader.require("image", metadata.image);
  reader.require("resolution", metadata.resolution_m);
  std::vector<double> origin;
  reader.require("origin", origin);
  if (origin.size() != 3) reader.fail("origin", "expected [x, y, yaw]");
  // map_server reads negate as an integer; true/false is accepted too.
  int negate = 0;
  try {
    reader.get("negate", negate);
  } catch (const InputError&) {
    bool negate_bool = false;
    reader.get("negate", negate_bool);
    negate = negate_bool ? 1 : 0;
  }
  if (negate != 0 && negate != 1) reader.fail("negate", "expected 0 or 1");
  metadata.negate = negate == 1;
  reader.get("occupied_thresh", metadata.occupied_thresh);
  reader.get("free_thresh", metadata.free_thresh);
  reader.get("mode", metadata.mode);
  reader.rejectUnknownKeys();

  if (metadata.image.empty()) reader.fail("image", "empty file name");
  if (!(metadata.resolution_m > 0.0) || !std::isfinite(metadata.resolution_m)) {
    reader.fail("resolution",
                "must be a positive number, got " + formatDouble(metadata.resolution_m));
  }
  for (const double value : origin) {
    if (!std::isfinite(value)) reader.fail("origin", "values must be finite");
  }
  metadata.origin = makePose2(origin[0], origin[1], origin[2]);
  const auto in_unit = [](double t) { return t >= 0.0 && t <= 1.0; };
  if (!in_unit(metadata.occupied_thresh)) reader.fail("occupied_thresh", "must lie in [0, 1]");
  if (!in_unit(metadata.free_thresh)) reader.fail("free_thresh", "must lie in [0, 1]");
  if (!(metadata.free_thresh < metadata.occupied_thresh)) {
    reader.fail("free_thresh", "must be below occupied_thresh (" +
                                   formatDouble(metadata.free_thresh) + " >= " +
                                   formatDouble(metadata.occupied_thresh) + ")");
  }
  if (metadata.mode != "trinary" && metadata.mode != "scale" && metadata.mode != "raw") {
    reader.fail("mode", "expected trinary, scale or raw, got '" + metadata.mode + "'");
  }
  return metadata;
}

// Log-odds of each pixel value 0..255 under the metadata's rule.
std::array<float, 256> logOddsTable(const MapMetadata& metadata) {
  const LogOddsModel model;
  std::array<float, 256> table{};
  for (int pixel = 0; pixel < 256; ++pixel) {
    const int value = metadata.negate ? 255 - pixel : pixel;
    float& entry = table[static_cast<std::size_t>(pixel)];
    if (metadata.mode == "raw" && value > 100) {
      entry = 0.0f;
      continue;
    }
    const double p = metadata.mode == "raw" ? value / 100.0 : (255 - value) / 255.0;
    if (p > metadata.occupied_thresh) {
      entry = model.clamp_max;
    } else if (p < metadata.free_thresh) {
      entry = model.clamp_min;
    } else {
      entry = metadata.mode == "trinary" ? 0.0f : logOddsFromProbability(p);
    }
  }
  return table;
}

}  // namespace

void writeMap(const OccupancyGrid& grid, const std::string& yaml_path, double occupied_thresh,
              double free_thresh) {
  if (grid.width() <= 0 || grid.height() <= 0) {
    throw std::invalid_argument("writeMap: the grid is empty");
  }
  if (!(free_thresh >= 0.0 && free_thresh < occupied_thresh && occupied_thresh <= 1.0)) {
    throw std::invalid_argument("writeMap: thresholds must satisfy 0 <= free < occupied <= 1");
  }
  const fs::path pgm_path = fs::path(yaml_path).replace_extension(".pgm");
  if (pgm_path == fs::path(yaml_path)) {
    throw InputError(yaml_path + ": the YAML path must not end in .pgm");
  }

  std::ofstream pgm(pgm_path, std::ios::binary);
  pgm << "P5\n# CREATOR: multilevel_mapping " << formatDouble(grid.resolution()) << " m/pix\n"
      << grid.width() << " " << grid.height() << "\n255\n";
  std::vector<char> row(static_cast<std::size_t>(grid.width()));
  for (int y = grid.height() - 1; y >= 0; --y) {
    for (int x = 0; x < grid.width(); ++x) {
      const CellState state = grid.state(CellIndex(x, y), occupied_thresh, free_thresh);
      const int value = state == CellState::kOccupied ? 0 : state == CellState::kFree ? 254 : 205;
      row[static_cast<std::size_t>(x)] = static_cast<char>(value);
    }
    pgm.write(row.data(), static_cast<std::streamsize>(row.size()));
  }
  pgm.close();
  if (!pgm) throw InputError(pgm_path.string() + ": cannot write the file");

  std::ofstream yaml(yaml_path);
  yaml << "image: " << yamlString(pgm_path.filename().string()) << "\n"
       << "resolution: " << formatDouble(grid.resolution()) << "\n"
       << "origin: [" << formatDouble(grid.origin().translation().x()) << ", "
       << formatDouble(grid.origin().translation().y()) << ", "
       << formatDouble(yawOf(grid.origin())) << "]\n"
       << "negate: 0\n"
       << "occupied_thresh: " << formatDouble(occupied_thresh) << "\n"
       << "free_thresh: " << formatDouble(free_thresh) << "\n"
       << "mode: trinary\n";
  yaml.close();
  if (!yaml) throw InputError(yaml_path + ": cannot write the file");
}

LoadedMap readMap(const std::string& yaml_path) {
  LoadedMap loaded;
  loaded.metadata = readMetadata(yaml_path);
  fs::path image_path(loaded.metadata.image);
  if (image_path.is_relative()) image_path = fs::path(yaml_path).parent_path() / image_path;
  std::error_code error;
  if (!fs::is_regular_file(image_path, error)) {
    throw InputError(yaml_path + ": image: cannot open '" + image_path.string() + "'");
  }
  const detail::PgmImage image = detail::readPgm(image_path.string());

  loaded.grid = OccupancyGrid(loaded.metadata.resolution_m, image.width, image.height,
                              loaded.metadata.origin);
  const std::array<float, 256> table = logOddsTable(loaded.metadata);
  for (int row = 0; row < image.height; ++row) {
    // Image row 0 is the top of the map, grid row 0 the bottom.
    const std::size_t image_row = static_cast<std::size_t>(image.height - 1 - row);
    for (int col = 0; col < image.width; ++col) {
      const std::uint8_t value =
          image.pixels[image_row * static_cast<std::size_t>(image.width) +
                       static_cast<std::size_t>(col)];
      loaded.grid.setLogOdds(CellIndex(col, row), table[value]);
    }
  }
  return loaded;
}

}  // namespace mlm
