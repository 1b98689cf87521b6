/**
 * @file virtual_bus.cpp
 * @brief Virtual bus: ordered delivery, fault hooks, virtual clock.
 */
#include "hal/virtual_bus.hpp"

#include <limits>

namespace hal {
namespace {

/// Arbitration key: lower wins. Standard frames sit above the 18 extension
/// bits and win a tie against an extended frame with the same base ID.
std::uint64_t priority_key(const CanFrame& f) {
  const std::uint64_t id = f.id;
  return (f.flags & kFlagExtended) != 0U ? ((id << 1U) | 1U) : (id << 19U);
}

bool earlier(std::uint64_t at_a, const CanFrame& a, std::uint64_t seq_a, std::uint64_t at_b,
             const CanFrame& b, std::uint64_t seq_b) {
  if (at_a != at_b) {
    return at_a < at_b;
  }
  const std::uint64_t ka = priority_key(a);
  const std::uint64_t kb = priority_key(b);
  return ka != kb ? ka < kb : seq_a < seq_b;
}

}  // namespace

// ---------------------------------------------------------------- VirtualPort

CanStatus VirtualPort::send(const CanFrame& frame) {
  if (bus_ == nullptr) {
    return CanStatus::kNotOpen;
  }
  if (health_.bus_off) {
    return CanStatus::kBusOff;
  }
  const std::uint8_t max_len = (frame.flags & kFlagFd) != 0U ? kMaxPayload : kClassicMaxPayload;
  if (frame.len > max_len || (frame.flags & kFlagError) != 0U) {
    return CanStatus::kBadFrame;
  }
  return bus_->submit(index_, frame) ? CanStatus::kOk : CanStatus::kTxFull;
}

CanStatus VirtualPort::receive(RxFrame& out, std::uint32_t timeout_us) {
  if (bus_ == nullptr) {
    return CanStatus::kNotOpen;
  }
  const std::uint64_t until = bus_->clock().now_us() + timeout_us;
  // Each step delivers one pending frame, so this ends within kMaxPendingFrames
  // steps per call (frames sent meanwhile are sent by this same thread).
  for (std::size_t step = 0U; size_ == 0U && step < kMaxPendingFrames; ++step) {
    const std::uint64_t next = bus_->next_delivery_us();
    if (next > until) {
      break;
    }
    bus_->deliver_next();
  }
  if (size_ == 0U) {
    bus_->clock().advance_to(until);
    return CanStatus::kTimeout;
  }
  out = queue_[head_];
  head_ = (head_ + 1U) % kNodeQueueFrames;
  --size_;
  return CanStatus::kOk;
}

CanStatus VirtualPort::set_filters(const CanFilter* filters, std::size_t count) {
  if (count > kMaxFilters) {
    return CanStatus::kTooManyFilters;
  }
  for (std::size_t i = 0U; i < count; ++i) {
    filters_[i] = filters[i];
  }
  filter_count_ = count;
  return CanStatus::kOk;
}

bool VirtualPort::passes(const CanFrame& f) const {
  if (filter_count_ == 0U || (f.flags & kFlagError) != 0U) {
    return true;
  }
  if ((f.flags & kFlagExtended) != 0U) {
    return false;  // filters match standard identifiers only, as SocketCanPort's and CtuCanPort's
  }
  for (std::size_t i = 0U; i < filter_count_; ++i) {
    if ((f.id & filters_[i].mask) == (filters_[i].id & filters_[i].mask)) {
      return true;
    }
  }
  return false;
}

void VirtualPort::take(const RxFrame& rx) {
  if ((rx.frame.flags & kFlagError) != 0U) {
    note_error_frame(rx.frame, health_);
  }
  if (!passes(rx.frame)) {
    return;
  }
  if (size_ == kNodeQueueFrames) {
    ++health_.rx_overflows;
    return;
  }
  queue_[(head_ + size_) % kNodeQueueFrames] = rx;
  ++size_;
}

// ---------------------------------------------------------------- VirtualBus

VirtualPort* VirtualBus::attach() {
  if (port_count_ >= kMaxVirtualNodes) {
    return nullptr;
  }
  VirtualPort& p = ports_[port_count_];
  p.bus_ = this;
  p.index_ = port_count_;
  ++port_count_;
  return &p;
}

bool VirtualBus::add_fault(const FaultRule& rule) {
  if (rule_count_ >= kMaxFaultRules) {
    return false;
  }
  rules_[rule_count_] = rule;
  rule_seen_[rule_count_] = 0U;
  ++rule_count_;
  return true;
}

void VirtualBus::clear_faults() {
  rule_count_ = 0U;
}

FaultRule* VirtualBus::matching_rule(const CanFrame& frame) {
  for (std::size_t i = 0U; i < rule_count_; ++i) {
    FaultRule& r = rules_[i];
    if (r.cob_id != kAnyCobId && r.cob_id != frame.id) {
      continue;
    }
    const std::uint32_t seen = rule_seen_[i]++;
    const bool active = seen >= r.skip && (r.count == 0U || seen - r.skip < r.count);
    if (active) {
      return &r;
    }
  }
  return nullptr;
}

bool VirtualBus::enqueue(std::size_t sender, const CanFrame& frame, std::uint64_t at_us) {
  if (pending_count_ >= kMaxPendingFrames) {
    ++overflows_;
    return false;
  }
  pending_[pending_count_] = Pending{at_us, seq_++, sender, frame};
  ++pending_count_;
  return true;
}

bool VirtualBus::submit(std::size_t sender, const CanFrame& frame) {
  const std::uint64_t at = clock_.now_us() + latency_us_;
  bool ok = true;
  bool on_bus = true;  // false: dropped or held back, so nothing overtakes the held one
  const FaultRule* rule = matching_rule(frame);
  if (rule == nullptr) {
    ok = enqueue(sender, frame, at);
  } else {
    ++faults_applied_;
    CanFrame changed = frame;
    switch (rule->kind) {
      case FaultKind::kDrop:
        on_bus = false;
        break;
      case FaultKind::kDelay:
        ok = enqueue(sender, frame, at + rule->param);
        break;
      case FaultKind::kDuplicate:
        ok = enqueue(sender, frame, at) && enqueue(sender, frame, at + rule->param);
        break;
      case FaultKind::kFlipBit:
        if (rule->param / 8U < changed.len) {
          changed.data[rule->param / 8U] = static_cast<std::uint8_t>(
              changed.data[rule->param / 8U] ^ (1U << (rule->param % 8U)));
        }
        ok = enqueue(sender, changed, at);
        break;
      case FaultKind::kReorder:
        if (!holding_) {
          holding_ = true;
          held_ = Pending{at, 0U, sender, frame};
          on_bus = false;
        } else {
          ok = enqueue(sender, frame, at);  // one frame is held at a time
        }
        break;
    }
  }
  if (on_bus && holding_) {
    // The held frame follows the frame that overtook it, 1 us later.
    holding_ = false;
    ok = enqueue(held_.sender, held_.frame, at + 1U) && ok;
  }
  return ok;
}

bool VirtualBus::inject(const CanFrame& frame, std::uint64_t at_us) {
  const std::uint64_t now = clock_.now_us();
  return enqueue(kExternal, frame, at_us < now ? now : at_us);
}

std::size_t VirtualBus::next_index() const {
  std::size_t best = pending_count_;
  for (std::size_t i = 0U; i < pending_count_; ++i) {
    const Pending& p = pending_[i];
    if (best == pending_count_ || earlier(p.at_us, p.frame, p.seq, pending_[best].at_us,
                                          pending_[best].frame, pending_[best].seq)) {
      best = i;
    }
  }
  return best;
}

std::uint64_t VirtualBus::next_delivery_us() const {
  const std::size_t i = next_index();
  return i == pending_count_ ? std::numeric_limits<std::uint64_t>::max() : pending_[i].at_us;
}

void VirtualBus::deliver_next() {
  const std::size_t i = next_index();
  if (i == pending_count_) {
    return;
  }
  const Pending p = pending_[i];
  pending_[i] = pending_[pending_count_ - 1U];
  --pending_count_;
  clock_.advance_to(p.at_us);
  RxFrame rx;
  rx.frame = p.frame;
  rx.rx_time_us = p.at_us;
  rx.rx_epoch_us = p.at_us;
  for (std::size_t n = 0U; n < port_count_; ++n) {
    if (n != p.sender) {
      ports_[n].take(rx);
    }
  }
}

void VirtualBus::advance_to(std::uint64_t t_us) {
  for (std::size_t step = 0U; step < kMaxPendingFrames && next_delivery_us() <= t_us; ++step) {
    deliver_next();
  }
  clock_.advance_to(t_us);
}

}  // namespace hal
