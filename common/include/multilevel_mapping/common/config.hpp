// Loading YAML into plain config structs: every key is read in one place, a key that nobody
// reads is an error that names the key and the file. ROS-free; yaml-cpp stays out of this header.
#pragma once

#include "multilevel_mapping/common/errors.hpp"

#include <array>
#include <memory>
#include <set>
#include <string>
#include <vector>

namespace YAML {
class Node;
}

namespace mlm {

/// A view of one YAML mapping (or sequence) that remembers which keys were read.
///
/// Typical use, with defaults kept in the struct:
///   ConfigReader reader = ConfigReader::fromFile(path);
///   reader.get("resolution_m", config.resolution_m);
///   reader.rejectUnknownKeys();
/// Errors throw `InputError` with "<where>: <key>: <problem>", where <where> is the file and
/// the path of the node inside it (for example `config/follower.yaml: grid`).
class ConfigReader {
 public:
  /// Parses a file; throws InputError naming the file when it is missing or not valid YAML.
  static ConfigReader fromFile(const std::string& path);
  /// Parses YAML text; `where` names its source in errors.
  static ConfigReader fromString(const std::string& yaml_text, const std::string& where);
  ConfigReader(const YAML::Node& node, std::string where);
  ~ConfigReader();
  ConfigReader(const ConfigReader& other);
  ConfigReader& operator=(const ConfigReader& other);

  const std::string& where() const { return where_; }
  bool has(const std::string& key) const;
  /// Whether `key` holds a single value (a number, a string, a bool) rather than a list or
  /// a mapping; false when absent.
  bool isScalar(const std::string& key) const;
  bool isMap() const;
  bool isSequence() const;
  /// Number of elements of a sequence.
  std::size_t size() const;

  /// Reads `key` into `value` when present (the default stays otherwise); throws InputError when
  /// the value has the wrong type. Every `get` marks the key as known.
  void get(const std::string& key, double& value);
  void get(const std::string& key, float& value);
  void get(const std::string& key, int& value);
  void get(const std::string& key, unsigned& value);
  void get(const std::string& key, bool& value);
  void get(const std::string& key, std::string& value);
  void get(const std::string& key, std::vector<double>& value);
  void get(const std::string& key, std::vector<std::string>& value);
  /// Like `get`, but throws InputError when the key is absent.
  template <class T>
  void require(const std::string& key, T& value) {
    if (!has(key)) fail(key, "required key is missing");
    get(key, value);
  }
  /// A fixed-size list of numbers, e.g. `[x, y]`; throws on another length.
  template <std::size_t N>
  void getArray(const std::string& key, std::array<double, N>& value) {
    if (!has(key)) return;
    std::vector<double> list;
    get(key, list);
    if (list.size() != N) fail(key, "expected a list of " + std::to_string(N) + " numbers");
    for (std::size_t i = 0; i < N; ++i) value[i] = list[i];
  }
  /// A list of points, e.g. `[[x, y], [x, y]]`, each of `dims` numbers.
  std::vector<std::vector<double>> getPoints(const std::string& key, std::size_t dims);

  /// The nested mapping or sequence under `key`, marked as known. Throws when absent.
  ConfigReader child(const std::string& key);
  /// A nested config struct: when `key` is present, `load(section, value)` with the reader of
  /// that section (a `void load(ConfigReader&, T&)` such as loadLidar2dConfig); else nothing.
  template <class T, class Load>
  void getSection(const std::string& key, T& value, Load&& load) {
    if (!has(key)) return;
    ConfigReader section = child(key);
    load(section, value);
  }
  /// Element `index` of a sequence.
  ConfigReader element(std::size_t index) const;

  /// Throws InputError naming the first key of this mapping that no `get`/`child` asked for.
  void rejectUnknownKeys() const;

  /// Throws InputError "<where>: <key>: <problem>".
  [[noreturn]] void fail(const std::string& key, const std::string& problem) const;

 private:
  std::unique_ptr<YAML::Node> node_;
  std::string where_;
  std::set<std::string> known_keys_;
};

}  // namespace mlm
