/**
 * @file peer_link.cpp
 * @brief The peer's verdicts (see peer_link.hpp).
 */
#include "firmware/engine/peer_link.hpp"

#include <algorithm>

namespace plc {

PeerLink::Received PeerLink::on_frame(const hal::CanFrame& frame, canp::LinkVerdict& v,
                                      canp::LinkFault& why) {
  const hal::Expected<canp::LinkVerdict, canp::LinkFault> decoded =
      canp::decode_link_verdict(id_ == ChannelId::kB, frame);
  if (!decoded) {
    why = decoded.error();
    return Received::kRefused;
  }
  v = decoded.value();
  const std::uint8_t counter = v.counter;
  const bool held = std::any_of(held_.begin(), held_.end(), [counter](const Held& h) {
    return h.valid && h.v.counter == counter;
  });
  if (held) {
    return Received::kRepeated;
  }
  held_[next_ % held_.size()] = Held{true, false, v};
  next_ = (next_ + 1U) % held_.size();
  return Received::kStored;
}

const canp::LinkVerdict* PeerLink::find(std::uint8_t counter) const {
  const auto* const it = std::find_if(held_.begin(), held_.end(), [counter](const Held& h) {
    return h.valid && !h.voted && h.v.counter == counter;
  });
  return it == held_.end() ? nullptr : &it->v;
}

void PeerLink::voted(std::uint8_t counter) {
  for (Held& h : held_) {
    // The signed distance in the counter's sequence, -128..127.
    const auto d = static_cast<std::int8_t>(static_cast<std::uint8_t>(h.v.counter - counter));
    if (d == 0) {
      h.voted = true;
    } else if (d < -kHeldWindow || d > kHeldWindow) {
      h.valid = false;
    }
  }
}

}  // namespace plc
