/**
 * @file bus_links.cpp
 * @brief The simulator's two field-bus links (bus_links.hpp).
 */
#include "sim/bus_links.hpp"

#include "can_protocol/icd.hpp"
#include "can_protocol/link.hpp"

namespace sim {
namespace {

constexpr std::uint64_t kVirtualStartUs = 1000000U;  ///< virtual time of cycle 0
constexpr std::uint64_t kRealtimeLeadUs = 20000U;    ///< first release after start-up

const hal::CanFilter kStoFilters[] = {{canp::kStoCobId, 0x7FFU},
                                      {canp::inverted_cob_id(canp::kStoCobId), 0x7FFU}};
const hal::CanFilter kVerdictFilters[] = {{canp::kLinkVerdictA, 0x7FFU},
                                          {canp::kLinkVerdictB, 0x7FFU}};

}  // namespace

bool FastLink::open(std::string& error) {
  plc_ = std::make_unique<plc::VirtualPlc>();
  if (!plc_->init(cell_, nullptr, nullptr, latency_us_, kVirtualStartUs)) {
    error = "the PLC refuses the cell (a channel's limits or its receivers)";
    return false;
  }
  port_ = plc_->field_bus().attach();
  if (port_ == nullptr || port_->set_filters(kStoFilters, 2U) != hal::CanStatus::kOk) {
    error = "cannot attach the drives to the virtual field bus";
    return false;
  }
  return true;
}

std::uint64_t FastLink::start_us() const {
  return kVirtualStartUs;
}

bool FastLink::wait_cycle(std::uint64_t planned_us, std::uint64_t& t_us) {
  plc_->run_until(planned_us);
  t_us = planned_us;
  return true;
}

bool FastLink::receive(hal::RxFrame& out) {
  return port_->receive(out, 0U) == hal::CanStatus::kOk;
}

bool FastLink::send(const hal::CanFrame& f, std::uint64_t at_us) {
  return plc_->inject(f, at_us);
}

bool FastLink::tap_link(std::string& error) {
  // One more receiver on the virtual link: the channels' deliveries to each
  // other do not change (every port gets its own copy; nothing is sent).
  link_tap_ = plc_ ? plc_->link_bus().attach() : nullptr;
  if (link_tap_ == nullptr || link_tap_->set_filters(kVerdictFilters, 2U) != hal::CanStatus::kOk) {
    error = "cannot listen to the virtual internal link";
    return false;
  }
  return true;
}

bool FastLink::receive_link(hal::RxFrame& out) {
  return link_tap_ != nullptr && link_tap_->receive(out, 0U) == hal::CanStatus::kOk;
}

bool RealLink::open(std::string& error) {
  const hal::CanStatus s = port_.open(iface_.c_str());
  if (s != hal::CanStatus::kOk) {
    error = "cannot open the field-bus interface " + iface_ + ": " + hal::can_status_name(s);
    return false;
  }
  if (port_.set_filters(kStoFilters, 2U) != hal::CanStatus::kOk) {
    error = "cannot set the STO filters on " + iface_;
    return false;
  }
  start_us_ = clock_.now_us() + kRealtimeLeadUs;
  timer_.start(start_us_, period_us_);
  return true;
}

bool RealLink::wait_cycle(std::uint64_t /*planned_us*/, std::uint64_t& t_us) {
  // A release the timer had to skip is not lost: its cycle runs at once,
  // late, with its own sample time (the drives' data stay consistent).
  if (backlog_ == 0U) {
    const hal::TimerTick tick = timer_.wait_next();
    if (!tick.ok) {
      return false;
    }
    missed_ += tick.missed;
    backlog_ = tick.missed + 1U;
    last_deadline_us_ = tick.deadline_us;
  }
  --backlog_;
  t_us = last_deadline_us_ - static_cast<std::uint64_t>(backlog_) * period_us_;
  return true;
}

bool RealLink::receive(hal::RxFrame& out) {
  return port_.receive(out, 0U) == hal::CanStatus::kOk;
}

bool RealLink::send(const hal::CanFrame& f, std::uint64_t /*at_us*/) {
  return port_.send(f) == hal::CanStatus::kOk;
}

bool RealLink::send_cycle(const hal::CanFrame* frames, std::size_t count, std::uint64_t /*at_us*/,
                          std::uint32_t /*spacing_us*/) {
  return port_.send_batch(frames, count).status == hal::CanStatus::kOk;
}

std::uint64_t RealLink::log_sent_us(std::uint64_t /*at_us*/) const {
  return hal::epoch_now_us();
}

}  // namespace sim
