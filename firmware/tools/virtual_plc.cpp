/**
 * @file virtual_plc.cpp
 * @brief The virtual-time loop: deliver, dispatch, poll, until the target time.
 */
#include "firmware/tools/virtual_plc.hpp"

#include <algorithm>
#include <iterator>

namespace plc {
namespace {

constexpr std::size_t kMaxStepsPerRun = 1000000U;

/// Hand every frame queued on @p port to @p handle; a silenced node's
/// frames are taken off its queue and dropped. The queue holds at most
/// kNodeQueueFrames, so that bounds each call.
template <typename Handle>
void deliver(hal::VirtualPort& port, bool alive, Handle handle) {
  // A virtual port's read fails only when the port is on no bus, and these
  // are attached; the count is not needed: every frame was handed over.
  (void)hal::receive_queued(port, hal::kNodeQueueFrames, [alive, &handle](const hal::RxFrame& rx) {
    if (alive) {
      handle(rx);
    }
  });
}

hal::Unexpected<StartRefusal> refused_by(const char* part) {
  return hal::Unexpected{StartRefusal{false, ChannelRefusal{}, part}};
}

}  // namespace

hal::Expected<void, StartRefusal> VirtualPlc::init(const CellConfig& cell, const CellConfig& cell_b,
                                                   EventSink* events_a, EventSink* events_b,
                                                   std::uint32_t latency_us,
                                                   std::uint64_t start_us) {
  field_.set_latency_us(latency_us);
  link_.set_latency_us(latency_us);
  field_.clock().advance_to(start_us);
  link_.clock().advance_to(start_us);
  Node& a = nodes_[0];
  Node& b = nodes_[1];
  a.field = field_.attach();
  b.field = field_.attach();
  drive_port_ = field_.attach();
  a.link = link_.attach();
  b.link = link_.attach();
  a.events = events_a;
  b.events = events_b;
  const hal::CanFilter sto[] = {{canp::kStoCobId, 0x7FFU},
                                {canp::inverted_cob_id(canp::kStoCobId), 0x7FFU}};
  if (a.field == nullptr || b.field == nullptr || drive_port_ == nullptr || a.link == nullptr ||
      b.link == nullptr || drive_port_->set_filters(sto, 2U) != hal::CanStatus::kOk) {
    return refused_by("the virtual buses refused a port or the drives' filters");
  }
  if (!drive_.configure(cell.cycle.srvt_us, cell.cycle.sct_us, start_us)) {
    return refused_by("the drives' STO receiver refused cycle.srvt_ms or cycle.sct_ms");
  }
  if (hal::Expected<void, StartRefusal> started =
          a.engine.init(cell, ChannelId::kA, core_a_, *a.field, *a.link, start_us);
      !started) {
    return started;
  }
  return b.engine.init(cell_b, ChannelId::kB, core_b_, *b.field, *b.link, start_us);
}

void VirtualPlc::drain_events() {
  for (Node& n : nodes_) {
    if (n.events != nullptr) {
      (void)n.engine.drain_events(*n.events);
    }
  }
}

bool VirtualPlc::inject(const hal::CanFrame& frame, std::uint64_t at_us) {
  return field_.inject(frame, at_us);
}

DriveView VirtualPlc::drive() const {
  DriveView v;
  const canp::StoSeen& last = drive_.last_pair();
  v.torque_permitted = drive_.torque_permitted();
  if (last.valid) {
    v.in_sequence = last.in_sequence;
    v.command = last.sample.command;
    v.state = last.sample.state;
    v.counter = last.sample.counter;
    v.pair_time_us = last.time_us;
  }
  v.rejections = drive_.stats().rejected;
  return v;
}

bool VirtualPlc::Node::runs(std::uint64_t now_us) {
  if (held_until_us == 0U) {
    return true;
  }
  if (now_us < held_until_us) {
    return false;  // held up: its frames wait in its queues
  }
  held_until_us = 0U;
  // The end of a hold: the link's queue first, as the Linux process takes it.
  deliver(*link, alive, [this](const hal::RxFrame& rx) { engine.on_link_frame(rx); });
  return true;
}

std::uint64_t VirtualPlc::Node::next_us(std::uint64_t t_us) const {
  if (!alive) {
    return t_us;
  }
  return held_until_us != 0U ? held_until_us : engine.next_deadline_us();
}

void VirtualPlc::drain(std::uint64_t now_us) {
  std::array<bool, 2> running{};
  for (std::size_t i = 0U; i < nodes_.size(); ++i) {
    running[i] = nodes_[i].runs(now_us);
  }
  // Both channels' field queues, then both link queues, then the drive's.
  for (std::size_t i = 0U; i < nodes_.size(); ++i) {
    Node& n = nodes_[i];
    if (running[i]) {
      deliver(*n.field, n.alive, [&n](const hal::RxFrame& rx) { n.engine.on_field_frame(rx); });
    }
  }
  for (std::size_t i = 0U; i < nodes_.size(); ++i) {
    Node& n = nodes_[i];
    if (running[i]) {
      deliver(*n.link, n.alive, [&n](const hal::RxFrame& rx) { n.engine.on_link_frame(rx); });
    }
  }
  deliver(*drive_port_, true,
          [this](const hal::RxFrame& rx) { drive_.on_frame(rx.frame, rx.rx_time_us); });
  for (std::size_t i = 0U; i < nodes_.size(); ++i) {
    if (nodes_[i].alive && running[i]) {
      nodes_[i].engine.poll(now_us);
    }
  }
  drive_.advance_to(now_us);  // SRVT and SCT as the drive judges them
}

void VirtualPlc::run_until(std::uint64_t t_us) {
  for (std::size_t step = 0U; step < kMaxStepsPerRun; ++step) {
    const std::uint64_t candidates[] = {t_us, field_.next_delivery_us(), link_.next_delivery_us(),
                                        nodes_[0].next_us(t_us), nodes_[1].next_us(t_us)};
    std::uint64_t next = *std::min_element(std::begin(candidates), std::end(candidates));
    const std::uint64_t now = field_.clock().now_us();
    next = next < now ? now : next;
    field_.advance_to(next);
    link_.advance_to(next);
    drain(next);
    drain_events();
    if (next >= t_us && field_.next_delivery_us() > t_us && link_.next_delivery_us() > t_us) {
      break;
    }
  }
}

}  // namespace plc
