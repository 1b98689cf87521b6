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

CycleAssembly::Added CycleAssembly::add(std::size_t axis_index, const canp::EncoderSample& s,
                                        EncoderCycle& complete) {
  if (axis_index >= canp::kAxisCount) {
    return Added::kPartial;
  }
  // Before the first decision from data the producers are starting: the
  // watchdog's counters are no sequence of theirs.
  if (have_data_decision_ && static_cast<std::uint8_t>(last_decided_ - s.counter) < kLateWindow) {
    return Added::kLate;
  }
  Slot& slot = slot_for(s.counter);
  slot.data.position_urad[axis_index] = s.position_urad;
  slot.data.velocity_mrad_s[axis_index] = s.velocity_mrad_s;
  slot.have = static_cast<std::uint8_t>(slot.have | (1U << axis_index));
  if (slot.have != kAllAxes) {
    return Added::kPartial;
  }
  complete = slot.data;
  complete.complete = true;
  return Added::kComplete;
}

void CycleAssembly::decided(std::uint8_t counter, bool from_data) {
  have_data_decision_ = have_data_decision_ || from_data;
  last_decided_ = counter;
  for (Slot& slot : slots_) {
    if (slot.used && counter_not_after(slot.counter, counter)) {
      slot.used = false;
    }
  }
}

}  // namespace plc
