/**
 * @file virtual_plc.hpp
 * @brief Both channels' cycle engines on a virtual field bus and a virtual
 * internal link, in virtual time: the PLC for bus replay and deterministic tests.
 *
 * Call init() once on a new instance. Frames from outside (a log, a test
 * producer) are injected onto the field
 * bus; a drive-side port sees what the PLC sends. Time moves only when
 * run_until() moves it, so a run is a pure function of its inputs.
 */
#pragma once

#include <array>
#include <cstdint>

#include "firmware/adapt/channel_cores.hpp"
#include "firmware/engine/cycle_engine.hpp"
#include "firmware/tools/sto_drive.hpp"
#include "hal/expected.hpp"
#include "hal/virtual_bus.hpp"

namespace plc {

/// What a drive on the field bus (canp::StoDrive) sees of the STO pair at a moment.
struct DriveView {
  /// Torque as the drive holds it: a valid pair with 0xA5, not older than
  /// SCT, in sequence, and no rejection since.
  bool torque_permitted{false};
  /// The last accepted pair followed the counter last taken: not the first
  /// after power-up or a resync.
  bool in_sequence{false};
  std::uint8_t command{canp::kSafeTorqueOff};                ///< the last accepted pair's command
  std::uint8_t state{canp::state_byte(PlcState::kStartup)};  ///< the pair's state byte
  std::uint8_t counter{0U};
  std::uint64_t pair_time_us{0U};
  std::uint32_t rejections{0U};  ///< frames or pairs the drive refused (halves let expire too)
};

/// The dual-channel PLC in virtual time.
class VirtualPlc {
 public:
  /**
   * @param link_latency_us time a frame takes on either virtual bus
   * @return why the PLC did not start: a channel refused the cell, or a part
   * of the virtual set-up did
   */
  [[nodiscard]] hal::Expected<void, StartRefusal> init(const CellConfig& cell, EventSink* events_a,
                                                       EventSink* events_b,
                                                       std::uint32_t latency_us,
                                                       std::uint64_t start_us) {
    return init(cell, cell, events_a, events_b, latency_us, start_us);
  }

  /// As init(), with channel B started on another cell (a configuration fault).
  [[nodiscard]] hal::Expected<void, StartRefusal> init(const CellConfig& cell_a,
                                                       const CellConfig& cell_b,
                                                       EventSink* events_a, EventSink* events_b,
                                                       std::uint32_t latency_us,
                                                       std::uint64_t start_us);

  /// A frame from outside onto the field bus, delivered at @p at_us.
  [[nodiscard]] bool inject(const hal::CanFrame& frame, std::uint64_t at_us);

  /// Run both channels until @p t_us: deliveries, deadlines, votes.
  void run_until(std::uint64_t t_us);

  /// Stop channel B (or A) taking part: it neither receives nor sends from now on.
  void silence(ChannelId id) { node(id).alive = false; }

  /**
   * @brief Hold channel @p id up until @p until_us, as its system might hold
   * a process up: its ports queue what comes, stamped as it came, and it
   * neither takes frames nor lets time pass. At @p until_us it takes the
   * link's queue, then the field's, then polls, as the Linux process does.
   */
  void hold(ChannelId id, std::uint64_t until_us) { node(id).held_until_us = until_us; }

  [[nodiscard]] CycleEngine& engine(ChannelId id) { return node(id).engine; }
  /// The drive at the time of the last run_until().
  [[nodiscard]] DriveView drive() const;
  [[nodiscard]] std::uint64_t now_us() const { return field_.clock().now_us(); }
  [[nodiscard]] hal::VirtualBus& field_bus() { return field_; }
  [[nodiscard]] hal::VirtualBus& link_bus() { return link_; }

 private:
  /// One channel as the virtual set-up runs it: its engine, its ports, its sink.
  struct Node {
    CycleEngine engine{};
    hal::VirtualPort* field{nullptr};
    hal::VirtualPort* link{nullptr};
    EventSink* events{nullptr};
    bool alive{true};                 ///< false once silenced
    std::uint64_t held_until_us{0U};  ///< 0: not held up
    /// Takes part in this drain (not held up); at the end of a hold it has
    /// taken its link's queue.
    [[nodiscard]] bool runs(std::uint64_t now_us);
    /// The time it next has something to do (its deadline or the end of its hold).
    [[nodiscard]] std::uint64_t next_us(std::uint64_t t_us) const;
  };

  [[nodiscard]] Node& node(ChannelId id) { return id == ChannelId::kA ? nodes_[0] : nodes_[1]; }
  void drain(std::uint64_t now_us);
  /// The front end's step: each engine's events to its sink (if any).
  void drain_events();

  hal::VirtualBus field_{};
  hal::VirtualBus link_{};
  hal::VirtualPort* drive_port_{nullptr};
  CoreA core_a_{};
  CoreB core_b_{};
  std::array<Node, 2> nodes_{};  ///< channel A, then B: the order of every step
  canp::StoDrive drive_{};
};

}  // namespace plc
