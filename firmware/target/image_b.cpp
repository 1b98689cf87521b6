/**
 * @file image_b.cpp
 * @brief Channel B's image: channel B's core (built by clang++ with the rest of the image).
 */
#include "firmware/target/image.hpp"

namespace target {

plc::ChannelId image_channel() {
  return plc::ChannelId::kB;
}

plc::ChannelCore& image_core() {
  static plc::CoreB core;
  return core;
}

}  // namespace target
