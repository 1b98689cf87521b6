/**
 * @file peer_link.cpp
 * @brief The peer's verdicts (see peer_link.hpp).
 */
#include "firmware/engine/peer_link.hpp"

namespace plc {

PeerLink::Received PeerLink::on_frame(const hal::CanFrame& frame, canp::LinkVerdict& v) {
  if (canp::decode_link_verdict(id_ == ChannelId::kB, frame, v) != canp::LinkFault::kNone) {
    return Received::kRefused;
  }
  if (find(v.counter) != nullptr) {
    return Received::kRepeated;
  }
  held_[next_ % held_.size()] = Held{true, v};
  next_ = (next_ + 1U) % held_.size();
  return Received::kStored;
}

const canp::LinkVerdict* PeerLink::find(std::uint8_t counter) const {
  for (const Held& h : held_) {
    if (h.valid && h.v.counter == counter) {
      return &h.v;
    }
  }
  return nullptr;
}

}  // namespace plc
