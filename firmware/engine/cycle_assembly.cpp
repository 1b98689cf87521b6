/**
 * @file cycle_assembly.cpp
 * @brief Collecting the encoder pairs of one counter (see cycle_assembly.hpp).
 */
#include "firmware/engine/cycle_assembly.hpp"

#include <algorithm>

namespace plc {
namespace {

constexpr std::uint8_t kAllAxes = (1U << canp::kAxisCount) - 1U;

}  // namespace

CycleAssembly::Slot& CycleAssembly::slot_for(std::uint8_t counter) {
  auto* const held = std::find_if(slots_.begin(), slots_.end(), [counter](const Slot& slot) {
    return slot.used && slot.counter == counter;
  });
  if (held != slots_.end()) {
    return *held;
  }
  // A new counter takes a free slot, or the one with the older counter.
  Slot* slot = !slots_[0].used ? &slots_[0] : (!slots_[1].used ? &slots_[1] : nullptr);
  if (slot == nullptr) {
    slot = counter_not_after(slots_[0].counter, slots_[1].counter) ? &slots_[0] : &slots_[1];
  }
  *slot = Slot{};
  slot->used = true;
  slot->counter = counter;
  slot->data.counter = counter;
  return *slot;
}

bool CycleAssembly::add(std::size_t axis_index, const canp::EncoderSample& s,
                        EncoderCycle& complete) {
  if (axis_index >= canp::kAxisCount) {
    return false;
  }
  if (have_data_decision_ &&
      static_cast<std::uint8_t>(last_data_counter_ - s.counter) < kLateWindow) {
    return false;
  }
  Slot& slot = slot_for(s.counter);
  slot.data.position_urad[axis_index] = s.position_urad;
  slot.data.velocity_mrad_s[axis_index] = s.velocity_mrad_s;
  slot.have = static_cast<std::uint8_t>(slot.have | (1U << axis_index));
  if (slot.have != kAllAxes) {
    return false;
  }
  complete = slot.data;
  complete.complete = true;
  return true;
}

void CycleAssembly::decided(std::uint8_t counter, bool from_data) {
  if (from_data) {
    have_data_decision_ = true;
    last_data_counter_ = counter;
  }
  for (Slot& slot : slots_) {
    if (slot.used && counter_not_after(slot.counter, counter)) {
      slot.used = false;
    }
  }
}

}  // namespace plc
