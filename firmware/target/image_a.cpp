/**
 * @file image_a.cpp
 * @brief Channel A's image: channel A's core (built by g++ with the rest of the image).
 */
#include "firmware/target/image.hpp"

namespace target {

plc::ChannelId image_channel() {
  return plc::ChannelId::kA;
}

plc::ChannelCore& image_core() {
  static plc::CoreA core;
  return core;
}

}  // namespace target
