/**
 * @file image.hpp
 * @brief What makes an image channel A's or channel B's: one small file per
 * image (image_a.cpp, built by g++; image_b.cpp, built by clang++) defines
 * these; everything else of the two images is the same source.
 */
#pragma once

#include "firmware/adapt/channel_cores.hpp"
#include "firmware/engine/peer_link.hpp"

namespace target {

/// The channel this image is.
[[nodiscard]] plc::ChannelId image_channel();
/// Its channel core (a static object: nothing is allocated).
[[nodiscard]] plc::ChannelCore& image_core();

}  // namespace target
