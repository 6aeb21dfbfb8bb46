#include "multilevel_mapping/base_station/json_writer.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace mlm::base_station {
namespace {

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buffer[8];
          std::snprintf(buffer, sizeof(buffer), "\\u%04x", static_cast<unsigned>(c));
          out += buffer;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

}  // namespace

void JsonWriter::prefix(const std::string& key) {
  if (!first_in_scope_.empty()) {
    if (!first_in_scope_.back()) text_ += ",";
    first_in_scope_.back() = false;
    text_ += "\n" + std::string(2 * first_in_scope_.size(), ' ');
    if (!key.empty()) text_ += quoted(key) + ": ";
  }
}

void JsonWriter::beginObject(const std::string& key) {
  prefix(key);
  text_ += "{";
  first_in_scope_.push_back(true);
}

void JsonWriter::endObject() { close('}'); }

void JsonWriter::beginArray(const std::string& key) {
  prefix(key);
  text_ += "[";
  first_in_scope_.push_back(true);
}

void JsonWriter::endArray() { close(']'); }

void JsonWriter::close(char bracket) {
  const bool empty = first_in_scope_.back();
  first_in_scope_.pop_back();
  if (!empty) text_ += "\n" + std::string(2 * first_in_scope_.size(), ' ');
  text_ += bracket;
  if (first_in_scope_.empty()) text_ += "\n";
}

void JsonWriter::number(const std::string& key, double value) {
  if (!std::isfinite(value)) {
    throw std::logic_error("JsonWriter: non-finite value for key '" + key + "'");
  }
  prefix(key);
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.9g", value);
  text_ += buffer;
}

void JsonWriter::integer(const std::string& key, long long value) {
  prefix(key);
  text_ += std::to_string(value);
}

void JsonWriter::boolean(const std::string& key, bool value) {
  prefix(key);
  text_ += value ? "true" : "false";
}

void JsonWriter::string(const std::string& key, const std::string& value) {
  prefix(key);
  text_ += quoted(value);
}

void JsonWriter::null(const std::string& key) {
  prefix(key);
  text_ += "null";
}

void JsonWriter::integerList(const std::string& key, const std::vector<long long>& values) {
  prefix(key);
  text_ += "[";
  for (std::size_t i = 0; i < values.size(); ++i) {
    text_ += (i ? ", " : "") + std::to_string(values[i]);
  }
  text_ += "]";
}

}  // namespace mlm::base_station
