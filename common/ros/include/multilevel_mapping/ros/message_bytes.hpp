// A ROS message as bytes and back, for the link's payloads and the base station's journal.
#pragma once

#include "multilevel_mapping/common/errors.hpp"

#include <ros/serialization.h>

#include <cstdint>
#include <string>
#include <vector>

namespace mlm::ros_bytes {

template <typename Message>
std::vector<std::uint8_t> serialize(const Message& msg) {
  std::vector<std::uint8_t> bytes(ros::serialization::serializationLength(msg));
  ros::serialization::OStream out(bytes.data(), static_cast<std::uint32_t>(bytes.size()));
  ros::serialization::serialize(out, msg);
  return bytes;
}

/// Throws InputError naming `where` when the bytes are not one whole message.
template <typename Message>
Message deserialize(const std::uint8_t* data, std::size_t size, const std::string& where) {
  Message msg;
  try {
    ros::serialization::IStream in(const_cast<std::uint8_t*>(data), static_cast<std::uint32_t>(size));
    ros::serialization::deserialize(in, msg);
    if (in.getLength() != 0) throw InputError(where + ": bytes after the message");
  } catch (const ros::Exception& e) {
    throw InputError(where + ": not a whole message: " + e.what());
  }
  return msg;
}

}  // namespace mlm::ros_bytes
