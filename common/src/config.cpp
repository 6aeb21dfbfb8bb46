#include "multilevel_mapping/common/config.hpp"

#include <yaml-cpp/yaml.h>

namespace mlm {
namespace {

template <class T>
T convert(const YAML::Node& node, const ConfigReader& reader, const std::string& key,
          const char* type_name) {
  try {
    return node.as<T>();
  } catch (const YAML::Exception&) {
    reader.fail(key, std::string("expected ") + type_name);
  }
}

}  // namespace

ConfigReader ConfigReader::fromFile(const std::string& path) {
  try {
    return ConfigReader(YAML::LoadFile(path), path);
  } catch (const YAML::BadFile&) {
    throw InputError(path + ": cannot open the file");
  } catch (const YAML::ParserException& e) {
    throw InputError(path + ": line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
}

ConfigReader ConfigReader::fromString(const std::string& yaml_text, const std::string& where) {
  try {
    return ConfigReader(YAML::Load(yaml_text), where);
  } catch (const YAML::ParserException& e) {
    throw InputError(where + ": line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
}

ConfigReader::ConfigReader(const YAML::Node& node, std::string where)
    : node_(std::make_unique<YAML::Node>(node)), where_(std::move(where)) {
  // An empty file is a valid config that keeps every default.
  if (!node_->IsNull() && !node_->IsMap() && !node_->IsSequence()) {
    throw InputError(where_ + ": expected a mapping of keys");
  }
}

ConfigReader::~ConfigReader() = default;

ConfigReader::ConfigReader(const ConfigReader& other)
    : node_(std::make_unique<YAML::Node>(*other.node_)),
      where_(other.where_),
      known_keys_(other.known_keys_) {}

ConfigReader& ConfigReader::operator=(const ConfigReader& other) {
  if (this != &other) {
    node_ = std::make_unique<YAML::Node>(*other.node_);
    where_ = other.where_;
    known_keys_ = other.known_keys_;
  }
  return *this;
}

bool ConfigReader::has(const std::string& key) const {
  return node_->IsMap() && (*node_)[key].IsDefined() && !(*node_)[key].IsNull();
}

bool ConfigReader::isScalar(const std::string& key) const {
  return has(key) && (*node_)[key].IsScalar();
}

bool ConfigReader::isMap() const { return node_->IsMap(); }
bool ConfigReader::isSequence() const { return node_->IsSequence(); }
std::size_t ConfigReader::size() const { return node_->IsSequence() ? node_->size() : 0; }

void ConfigReader::get(const std::string& key, double& value) {
  known_keys_.insert(key);
  if (has(key)) value = convert<double>((*node_)[key], *this, key, "a number");
}

void ConfigReader::get(const std::string& key, float& value) {
  known_keys_.insert(key);
  if (has(key)) value = convert<float>((*node_)[key], *this, key, "a number");
}

void ConfigReader::get(const std::string& key, int& value) {
  known_keys_.insert(key);
  if (has(key)) value = convert<int>((*node_)[key], *this, key, "an integer");
}

void ConfigReader::get(const std::string& key, unsigned& value) {
  known_keys_.insert(key);
  if (!has(key)) return;
  const long long parsed = convert<long long>((*node_)[key], *this, key, "an integer");
  if (parsed < 0) fail(key, "expected a non-negative integer");
  value = static_cast<unsigned>(parsed);
}

void ConfigReader::get(const std::string& key, bool& value) {
  known_keys_.insert(key);
  if (has(key)) value = convert<bool>((*node_)[key], *this, key, "true or false");
}

void ConfigReader::get(const std::string& key, std::string& value) {
  known_keys_.insert(key);
  if (!has(key)) return;
  if (!(*node_)[key].IsScalar()) fail(key, "expected a string");
  value = (*node_)[key].as<std::string>();
}

void ConfigReader::get(const std::string& key, std::vector<double>& value) {
  known_keys_.insert(key);
  if (!has(key)) return;
  if (!(*node_)[key].IsSequence()) fail(key, "expected a list of numbers");
  value = convert<std::vector<double>>((*node_)[key], *this, key, "a list of numbers");
}

void ConfigReader::get(const std::string& key, std::vector<std::string>& value) {
  known_keys_.insert(key);
  if (!has(key)) return;
  if (!(*node_)[key].IsSequence()) fail(key, "expected a list of strings");
  value = convert<std::vector<std::string>>((*node_)[key], *this, key, "a list of strings");
}

std::vector<std::vector<double>> ConfigReader::getPoints(const std::string& key,
                                                         std::size_t dims) {
  known_keys_.insert(key);
  std::vector<std::vector<double>> points;
  if (!has(key)) return points;
  const YAML::Node list = (*node_)[key];
  if (!list.IsSequence()) fail(key, "expected a list of points");
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string item = key + "[" + std::to_string(i) + "]";
    if (!list[i].IsSequence() || list[i].size() != dims) {
      fail(item, "expected a point of " + std::to_string(dims) + " numbers");
    }
    points.push_back(convert<std::vector<double>>(list[i], *this, item, "numbers"));
  }
  return points;
}

ConfigReader ConfigReader::child(const std::string& key) {
  known_keys_.insert(key);
  if (!has(key)) fail(key, "required section is missing");
  const YAML::Node sub = (*node_)[key];
  if (!sub.IsMap() && !sub.IsSequence()) fail(key, "expected a mapping or a list");
  return ConfigReader(sub, where_ + ": " + key);
}

ConfigReader ConfigReader::element(std::size_t index) const {
  if (!node_->IsSequence() || index >= node_->size()) {
    throw InputError(where_ + ": no element " + std::to_string(index));
  }
  const YAML::Node sub = (*node_)[index];
  if (!sub.IsMap()) {
    throw InputError(where_ + "[" + std::to_string(index) + "]: expected a mapping of keys");
  }
  return ConfigReader(sub, where_ + "[" + std::to_string(index) + "]");
}

void ConfigReader::rejectUnknownKeys() const {
  if (!node_->IsMap()) return;
  for (const auto& entry : *node_) {
    // A key may be anything in YAML (null, a list, a tagged node); ours are plain names.
    if (!entry.first.IsScalar()) {
      throw InputError(where_ + ": line " + std::to_string(entry.first.Mark().line + 1) +
                       ": a key must be a plain name");
    }
    const std::string& key = entry.first.Scalar();
    if (known_keys_.count(key) == 0) fail(key, "unknown key");
  }
}

void ConfigReader::fail(const std::string& key, const std::string& problem) const {
  throw InputError(where_ + ": " + key + ": " + problem);
}

}  // namespace mlm
