// A minimal streaming JSON writer for reports: objects, arrays, numbers, strings. ROS-free.
#pragma once

#include <string>
#include <vector>

namespace mlm::base_station {

/// Writes pretty-printed JSON. Keys and values are added in order; the writer inserts commas.
/// A non-finite number is a programming error here: a value that was not measured is left out
/// by the caller, never written as NaN or 0.
class JsonWriter {
 public:
  void beginObject(const std::string& key = "");
  void endObject();
  /// An array; its elements are added with an empty key (objects, numbers, ...).
  void beginArray(const std::string& key = "");
  void endArray();
  void number(const std::string& key, double value);
  void integer(const std::string& key, long long value);
  void boolean(const std::string& key, bool value);
  void string(const std::string& key, const std::string& value);
  /// JSON null: a value that was looked for and not found (a robot never localized), unlike a
  /// value that was not measured at all, which is left out.
  void null(const std::string& key);
  void integerList(const std::string& key, const std::vector<long long>& values);
  const std::string& text() const { return text_; }

 private:
  void prefix(const std::string& key);
  void close(char bracket);

  std::string text_;
  std::vector<bool> first_in_scope_;
};

}  // namespace mlm::base_station
