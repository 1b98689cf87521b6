/**
 * @file cycle_engine.hpp
 * @brief One channel's cycle: pair receiver, cycle assembly, the channel's
 * input stage and checks, the verdict exchange over the internal link, the
 * voter, and this channel's half of the STO pair.
 *
 * Event-driven and time-as-a-parameter, so that the same engine runs as a
 * Linux process on SocketCAN and in virtual time on the virtual bus (replay,
 * tests). Timeline of cycle k (T = the cell's period):
 *   1. the six encoder pairs carrying counter k are accepted: the cycle is
 *      complete; the freshest accepted handle pair (not older than SCT) is
 *      taken with it (the handle is its own producer with its own counter);
 *   2. the channel evaluates it and sends its verdict for k on the link;
 *   3. it votes as soon as the peer's verdict for k is there, or when the
 *      peer deadline (3T/4 after its own verdict) passes without it (then
 *      the peer counts as missing: a trip);
 *   4. it sends its STO half for k: channel A the normal frame 0x101,
 *      channel B the inverted frame 0x102.
 * Watchdog: when no cycle has been decided for 1.5 T, the next counter is
 * decided as incomplete (inputs missing), so that an STO half leaves every
 * cycle even when the inputs stop, with contiguous counters.
 * A receiver whose producer exceeded SCT is reset once its outage is seen
 * (the ICD's first pair after a reset is accepted with any counter), so the
 * bus can resynchronise; the outage itself has tripped the PLC already.
 * No allocation, bounded loops, fixed storage.
 */
#pragma once

#include <array>
#include <cstdint>

#include "can_protocol/icd.hpp"
#include "can_protocol/link.hpp"
#include "can_protocol/srdo_router.hpp"
#include "firmware/adapt/channel_cores.hpp"
#include "firmware/config/cell_config.hpp"
#include "firmware/engine/events.hpp"
#include "firmware/voter/voter.hpp"
#include "hal/can_port.hpp"

namespace plc {

enum class ChannelId : std::uint8_t { kA, kB };

/// What the engine did in its last vote (for tests and the replay's CSV).
struct CycleRecord {
  std::uint8_t counter{0U};
  std::uint8_t own_bits{0U};
  std::uint8_t peer_bits{0U};
  bool peer_present{false};
  std::uint8_t command{canp::kSafeTorqueOff};
  PlcState state{PlcState::kStartup};
  VoteCause cause{VoteCause::kNotReset};
  std::uint64_t time_us{0U};
};

/// Told of every vote (the replay collects its rows through it).
class CycleListener {
 public:
  CycleListener() = default;
  CycleListener(const CycleListener&) = delete;
  CycleListener& operator=(const CycleListener&) = delete;
  CycleListener(CycleListener&&) = delete;
  CycleListener& operator=(CycleListener&&) = delete;
  virtual ~CycleListener() = default;
  virtual void on_vote(ChannelId id, const CycleRecord& record) = 0;
};

/// One channel's cycle engine.
class CycleEngine {
 public:
  CycleEngine() : voter_{0U} {}

  /**
   * @brief Set up for @p cell as channel @p id on the given ports.
   * @param sink may be nullptr (no event log)
   * @return false when the channel refuses the cell or a receiver is refused
   */
  [[nodiscard]] bool init(const CellConfig& cell, ChannelId id, ChannelCore& core,
                          hal::CanPort& field, hal::CanPort& link, EventSink* sink,
                          std::uint64_t now_us);

  /// A frame received on the field bus.
  void on_field_frame(const hal::RxFrame& rx);
  /// A frame received on the internal link.
  void on_link_frame(const hal::RxFrame& rx);
  /// Let time pass: peer deadline, watchdog, SRVT and SCT.
  void poll(std::uint64_t now_us);
  /// The next time poll() has something to do.
  [[nodiscard]] std::uint64_t next_deadline_us() const;
  /// Shutting down: send this channel's half as safe torque off.
  void send_safe_stop(std::uint64_t now_us);

  [[nodiscard]] PlcState state() const { return voter_.state(); }
  [[nodiscard]] const CycleRecord& last_cycle() const { return last_; }
  /// Cycles voted since start (each sent one STO half).
  [[nodiscard]] std::uint32_t cycles_voted() const { return voted_; }
  [[nodiscard]] const canp::SrdoRouter& router() const { return router_; }
  /// Be told of every vote from now on (nullptr: nobody).
  void set_listener(CycleListener* listener) { listener_ = listener; }

 private:
  struct Slot {
    bool used{false};
    std::uint8_t counter{0U};
    std::uint8_t have{0U};  ///< bit i: axis i+1 accepted for this counter
    EncoderCycle data{};
  };
  struct PeerVerdict {
    bool valid{false};
    canp::LinkVerdict v{};
    std::uint64_t time_us{0U};
  };

  void decide(std::uint8_t counter, const EncoderCycle& data, std::uint64_t now_us);
  void vote(std::uint64_t now_us);
  void emit(std::uint64_t t, const char* event, const char* check, double value, double bound,
            const char* detail, std::uint32_t number);
  void report_trip(const VoteOutput& out, std::uint64_t now_us);
  void resync_timed_out(std::uint64_t now_us);
  /**
   * @brief A doubt about the field bus (a rejection or a bus error): kept,
   * the first of them, until the next decision, and logged as @p event with
   * @p detail (rate-limited).
   */
  void field_doubt(std::uint64_t t_us, const char* event, const char* cause, const char* detail,
                   std::uint32_t id);
  /// The same for the internal link, until the next vote.
  void link_doubt(std::uint64_t t_us, const char* cause, std::uint32_t id);
  /// The routing of one field-bus frame (on_field_frame adds the expiries).
  /// @return whether a pending half of the frame's object expired first
  bool on_field_frame_routed(const hal::RxFrame& rx);
  /// Halves the receivers rejected on their own as time passed (srvt_timeout).
  /// Rejection and bus-error events are rate-limited per second of time.
  [[nodiscard]] bool may_log_rejection(std::uint64_t t_us);
  [[nodiscard]] const PeerVerdict* peer_for(std::uint8_t counter) const;
  /// How long to wait for the peer's verdict: 3/4 of the cycle, so that the
  /// STO half for k leaves before cycle k + 1 is due.
  [[nodiscard]] std::uint32_t peer_wait_us() const { return cell_.cycle.period_us / 4U * 3U; }

  ChannelId id_{ChannelId::kA};
  ChannelCore* core_{nullptr};
  hal::CanPort* field_{nullptr};
  hal::CanPort* link_{nullptr};
  EventSink* sink_{nullptr};
  CycleListener* listener_{nullptr};
  CellConfig cell_{};
  canp::SrdoRouter router_{};
  Voter voter_;

  std::array<Slot, 2> slots_{};
  bool have_handle_{false};
  canp::HandleSample handle_{};
  std::array<bool, canp::kMaxSrdos> outage_seen_{};

  bool decided_any_{false};
  std::uint8_t last_decided_{0U};
  bool have_data_decision_{false};
  std::uint8_t last_data_counter_{0U};
  bool peer_seen_{true};
  /// A rejected frame or a bus error on the field bus since the last
  /// decision (its cause; nullptr: none): the next cycle's inputs are not ok.
  const char* field_doubt_{nullptr};
  /// A rejected link frame since the last vote (its cause; nullptr: none):
  /// the next vote counts the peer as missing.
  const char* link_doubt_{nullptr};
  bool field_doubt_episode_{false};  ///< the last decision had a field doubt (logged)
  bool link_doubt_episode_{false};   ///< the last vote had a link doubt (logged)
  std::uint8_t next_counter_{0U};
  std::uint64_t watchdog_us_{0U};

  bool vote_pending_{false};
  std::uint8_t pending_counter_{0U};
  std::uint8_t pending_bits_{0U};
  CoreResult pending_result_{};
  std::uint64_t peer_deadline_us_{0U};

  std::array<PeerVerdict, 4> peer_{};
  std::size_t peer_next_{0U};

  CycleRecord last_{};
  std::uint32_t voted_{0U};
  std::uint32_t events_this_second_{0U};
  std::uint64_t event_second_{0U};
};

/// Stable name of a PLC state ("run", "tripped", "fault", "startup").
[[nodiscard]] const char* state_name(PlcState s);

}  // namespace plc
