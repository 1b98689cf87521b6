/**
 * @file cycle_engine.hpp
 * @brief One channel's cycle: the pair receivers, the cycle assembly, the
 * channel's input stage and checks, the verdict exchange over the internal
 * link, the voter, and this channel's half of the STO pair.
 *
 * Event-driven and time-as-a-parameter, so that the same engine runs as a
 * Linux process on SocketCAN and in virtual time on the virtual bus (replay,
 * tests). Timeline of cycle k (T = the cell's period):
 *   1. the six encoder pairs carrying counter k are accepted: the cycle is
 *      complete (CycleAssembly); the freshest accepted handle pair (not older
 *      than SCT) is taken with it (the handle is its own producer with its
 *      own counter);
 *   2. the channel evaluates it and sends its verdict for k on the link;
 *   3. it votes as soon as the peer's verdict for k is there, or when the
 *      peer deadline (3T/4 after its own verdict) passes without it (then
 *      the peer counts as missing: a trip);
 *   4. it sends its STO half for k: channel A the normal frame 0x101,
 *      channel B the inverted frame 0x102.
 * Cycle k + 1 complete while the vote of k still waits (the frames of both
 * came together, after a stall of the producer or of this channel): k + 1
 * is decided at once and voted after k, each vote with its own peer verdict
 * and deadline, so the STO halves keep counter order and each still leaves
 * by its own deadline.
 * Watchdog: when no cycle has been decided for 1.5 T, the next counter is
 * decided as incomplete (inputs missing), so that STO halves keep leaving
 * (every 1.5 T) when the inputs stop, with contiguous counters. Not every
 * T: producers that come late gain 0.5 T a cycle on it and are decided from
 * data again. A cycle it decided whose data then completes is decided a
 * second time, from that data (can_protocol/ICD.md: its counter repeats).
 * A receiver whose producer exceeded SCT is reset once its outage is seen
 * (the ICD's first pair after a reset is accepted with any counter), so the
 * bus can resynchronise; the outage itself has tripped the PLC already.
 *
 * Contexts. Every function runs in one context, the cycle task (Linux: the
 * process's SCHED_FIFO thread; a target: its main loop), never in an
 * interrupt, and none waits:
 *   - receive: on_field_frame() and on_link_frame(), once per frame the port
 *     has queued, in arrival order; receive_queued() takes both ports'
 *     queues, the link's first. A frame that completes a cycle or brings
 *     the awaited peer verdict makes the engine decide or vote at once, so
 *     its link verdict and STO half leave from here.
 *   - time: poll(), after each batch of frames and at next_deadline_us():
 *     the peer deadline, the watchdog, SRVT and SCT. It may vote and send.
 *     It judges on all the frames that had come by its time, wherever the
 *     cycle task was held up: a front end reads its time before the queues
 *     (the board), or after them and, when due_at() says poll() will judge
 *     something then, takes the queues once more (the Linux process). A
 *     frame so taken may be later than that time, which the judgements
 *     take as no time passed. The other way round, a field frame that
 *     arrived after a deadline (the port stamps arrivals: SocketCAN) is
 *     taken only once the engine has judged that deadline at its own time
 *     (catch_up()), so the decisions follow when the frames came, not the
 *     moment the task got to them.
 *   - either context: a vote about to be made without the peer's verdict
 *     (its deadline passed, judged by the clock or by a later field frame's
 *     receive time, or a third cycle completed) first takes what the link
 *     has queued, so a verdict that came while the task was held up after
 *     its last read of the link still counts.
 *   - front end: drain_events(), after receive and time, hands the cycle's
 *     events to the log. It is the only path to any I/O other than the two
 *     safety sends; its sink refuses rather than waits, and the ring keeps
 *     what it refused (a full ring drops its oldest and says so). While
 *     vote_pending() (this channel's verdict is out, its STO half is not)
 *     the front end holds all of its log I/O: the half must not wait behind
 *     the lines of its own cycle. The hold ends at the latest at the peer
 *     deadline, 3T/4 after the verdict.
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
#include "firmware/engine/cycle_assembly.hpp"
#include "firmware/engine/doubts.hpp"
#include "firmware/engine/events.hpp"
#include "firmware/engine/peer_link.hpp"
#include "firmware/voter/voter.hpp"
#include "hal/can_port.hpp"
#include "hal/expected.hpp"

namespace plc {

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

/// Told of every vote, after its STO half has been sent (the replay collects its rows through it).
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

/// Send one channel's STO half: A the normal frame, B the inverted one.
[[nodiscard]] hal::CanStatus send_sto_half(hal::CanPort& field, ChannelId id,
                                           const canp::StoSample& sto);

/// Events a cycle engine holds until the front end drains them: a trip
/// cycle logs a handful, rejections are rate-limited to 100 per second, so a
/// second of rejections and a trip fit between two drains.
inline constexpr std::size_t kEventRingCapacity = 128U;

/// Why an engine (or the virtual PLC) did not start.
struct StartRefusal {
  bool by_channel{false};    ///< the channel refused the cell: see channel
  ChannelRefusal channel{};  ///< when by_channel
  const char* part{""};      ///< otherwise the part that refused, and what it refused
};

/// One sentence: the channel's refusal, or the part that refused.
void describe(const StartRefusal& refusal, std::array<char, kRefusalTextCapacity>& out);

/// One channel's cycle engine.
class CycleEngine {
 public:
  CycleEngine() : voter_{0U} {}

  /**
   * @brief Set up for @p cell as channel @p id on the given ports.
   * @return why not: the channel refused the cell (and what of it), or the
   * SRDO receivers or a port's filters were refused
   */
  [[nodiscard]] hal::Expected<void, StartRefusal> init(const CellConfig& cell, ChannelId id,
                                                       ChannelCore& core, hal::CanPort& field,
                                                       hal::CanPort& link, std::uint64_t now_us);

  /// Receive context: a frame received on the field bus.
  void on_field_frame(const hal::RxFrame& rx);
  /// Receive context: a frame received on the internal link.
  void on_link_frame(const hal::RxFrame& rx);
  /**
   * @brief Receive context: what the ports have queued, up to @p max_frames
   * each, in batches of Batch, the link's first. A peer verdict that came
   * before the front end got to read is so taken before the next cycle's
   * frames are decided: its STO half leaves before that cycle is computed,
   * and a vote past the deadline needs no look at the link (one that comes
   * during the field's read is taken by look_at_link() before a vote
   * without it).
   * @p link_ready and @p field_ready: the front end's wait reported frames
   * there (a front end without such a wait passes true).
   */
  template <std::size_t Batch>
  void receive_queued(hal::CanPort& link, bool link_ready, hal::CanPort& field, bool field_ready,
                      std::size_t max_frames) {
    // The count is the port's business; a failed read is held until the
    // next frame or poll makes it a doubt (a read only copies and flags).
    if (link_ready) {
      hold_port_failure(
          link_port_failure_,
          hal::receive_queued<Batch>(link, max_frames, [this](const hal::RxFrame& rx) {
            on_link_frame(rx);
          }).status);
    }
    if (field_ready) {
      hold_port_failure(
          field_port_failure_,
          hal::receive_queued<Batch>(field, max_frames, [this](const hal::RxFrame& rx) {
            on_field_frame(rx);
          }).status);
    }
  }
  /// Time context: let time pass: peer deadline, watchdog, SRVT and SCT.
  void poll(std::uint64_t now_us);
  /// The next time poll() has something to do.
  [[nodiscard]] std::uint64_t next_deadline_us() const;
  /**
   * @brief poll(@p now_us) would judge something by the clock: a vote's
   * peer deadline, the watchdog, a half waiting past SRVT, a producer past
   * SCT (its outage not yet counted or its receiver not yet reset). A front
   * end that read its clock after taking the queues takes them once more
   * when so, before the poll: a frame that came in time and waits there
   * (the peer's verdict, a pair's second half) must not be judged missing
   * because the front end was held up between the two reads.
   */
  [[nodiscard]] bool due_at(std::uint64_t now_us) const;
  /// Shutting down: send this channel's half as safe torque off.
  void send_safe_stop(std::uint64_t now_us);

  /// Front-end context: offer the held events to @p sink, oldest first.
  /// @return the number it took
  std::size_t drain_events(EventSink& sink) { return events_.drain_to(sink); }
  [[nodiscard]] const EventRing<kEventRingCapacity>& events() const { return events_; }

  /// This channel's verdict for a cycle is on the link and its STO half for
  /// that cycle is not sent yet (the peer's verdict and the peer deadline
  /// are both still to come).
  [[nodiscard]] bool vote_pending() const { return pending_count_ > 0U; }

  [[nodiscard]] PlcState state() const { return voter_.state(); }
  [[nodiscard]] const CycleRecord& last_cycle() const { return last_; }
  /// Cycles voted since start (each sent one STO half).
  [[nodiscard]] std::uint32_t cycles_voted() const { return voted_; }
  [[nodiscard]] const canp::SrdoRouter& router() const { return router_; }
  /// Be told of every vote from now on (nullptr: nobody).
  void set_listener(CycleListener* listener) { listener_ = listener; }

 private:
  /// A cycle decided and sent on the link, waiting for the peer's verdict.
  struct PendingVote {
    std::uint8_t counter{0U};
    std::uint8_t bits{0U};
    CoreResult result{};
    std::uint64_t deadline_us{0U};
    // The handle as it stood when the verdict was made: the vote judges the
    // same inputs the verdict did, whenever the peer's verdict arrives.
    canp::HandleSample handle{};
    bool handle_present{false};
  };

  void decide(std::uint8_t counter, const EncoderCycle& data, std::uint64_t now_us);
  [[nodiscard]] std::uint8_t verdict_bits(const EncoderCycle& data, CoreResult& r,
                                          bool handle_present, std::uint64_t now_us);
  /// Vote the oldest pending cycle now, with the peer's verdict if it is in.
  void vote(std::uint64_t now_us);
  /// Vote, oldest first, every pending cycle whose peer verdict is in or
  /// whose peer deadline has passed; stop at the first still waiting.
  void vote_due(std::uint64_t now_us);
  void emit(std::uint64_t t_us, EventKind kind, const char* check, double value, double bound,
            const char* detail, std::uint32_t number) {
    emit_for(last_decided_, t_us, kind, check, value, bound, detail, number);
  }
  /// An event of cycle @p cycle (a vote's events name the cycle voted).
  void emit_for(std::uint8_t cycle, std::uint64_t t_us, EventKind kind, const char* check,
                double value, double bound, const char* detail, std::uint32_t number);
  void report_trip(const PendingVote& voted, const VoteOutput& out, std::uint64_t now_us);
  void resync_timed_out(std::uint64_t now_us);
  /// Frames the ports lost (a full receive queue) and failed reads of a port
  /// are doubts like rejections: the field's spoils the next decision, the
  /// link's the next vote.
  void note_port_health(std::uint64_t now_us);
  void field_doubt(std::uint64_t t_us, EventKind kind, const char* cause, const char* detail,
                   std::uint32_t id);
  void link_doubt(std::uint64_t t_us, EventKind kind, const char* cause, const char* detail,
                  std::uint32_t id);
  /// The routing of one field-bus frame (on_field_frame adds the expiries).
  /// @return whether a waiting half of the frame's object expired first
  bool on_field_frame_routed(const hal::RxFrame& rx);
  [[nodiscard]] bool handle_present(std::uint64_t now_us) const;
  /**
   * A vote about to be made without the peer's verdict first takes what the
   * link has queued: a verdict that came in time waits there when the cycle
   * task was held up after its last read of the link (a field frame or the
   * clock then says the deadline has passed). Costs a receive only then;
   * not re-entered from the votes its frames make.
   */
  void look_at_link();
  /// Keep the first failure of a port's read until note_port_health() takes it.
  static void hold_port_failure(hal::CanStatus& held, hal::CanStatus status) {
    if (held == hal::CanStatus::kOk) {
      held = status;
    }
  }
  /**
   * Before a field frame that arrived at @p rx_time_us is taken: poll at
   * every deadline (peer deadline, watchdog) that passed before it, oldest
   * first, as an engine that was not held up would have. So a decision
   * follows when the frames came, not when the cycle task got to them: a
   * channel held up across the watchdog decides the late cycle as its awake
   * peer did (both see the same kernel stamps on one host), and as the
   * replay of the bus log does. A frame that arrived at a deadline itself is
   * taken first, as the replay delivers it. At most kCatchUpPolls polls at
   * deadlines (3.75 T deep when each poll only decides or only votes, up to
   * 6 T when the peer's verdicts are in), then one at the frame's time for
   * what is left, so that a long hold-up sends no burst of stale verdicts
   * and halves; such a hold-up has the awake peer vote without this
   * channel's verdicts meanwhile: a trip. The votes and events caught up
   * carry their deadlines' times, earlier than the frame's. Only for a port
   * whose stamps are arrival times (catch_up_): a controller's driver that
   * stamps a frame when it reads it says nothing of when it came.
   */
  void catch_up(std::uint64_t rx_time_us);
  static constexpr std::size_t kCatchUpPolls = 4U;
  /// The field port's stamps are arrival times: catch_up() before each frame.
  bool catch_up_{true};
  /// Receiver @p i is past SCT and its outage not yet answered with a reset.
  [[nodiscard]] bool resync_due(std::size_t i, std::uint64_t now_us) const;

  ChannelId id_{ChannelId::kA};
  ChannelCore* core_{nullptr};
  hal::CanPort* field_{nullptr};
  CycleListener* listener_{nullptr};
  CellConfig cell_{};
  canp::SrdoRouter router_{};
  std::array<bool, canp::kMaxSrdos> outage_seen_{};
  CycleAssembly assembly_{};
  PeerLink peer_{};
  Voter voter_;

  Doubt field_doubt_{};  ///< spoils the next decision
  Doubt link_doubt_{};   ///< spoils the next vote
  LogRateLimit rejection_log_{};
  std::uint32_t field_lost_seen_{0U};
  std::uint32_t link_lost_seen_{0U};
  /// A read of the port that failed (not open, interface down, an I/O
  /// error), kOk when none: a doubt at the next frame or poll.
  hal::CanStatus field_port_failure_{hal::CanStatus::kOk};
  hal::CanStatus link_port_failure_{hal::CanStatus::kOk};

  /// A look takes at most what a peer sends in two cycles of waiting votes.
  static constexpr std::size_t kLookFrames = 4U;
  bool looking_{false};
  std::uint8_t last_decided_{0U};
  std::uint8_t next_counter_{0U};
  std::uint64_t watchdog_us_{0U};
  /// Decided cycles waiting for their votes, oldest first. Two: a cycle
  /// completing before the peer's verdict for the one before (two cycles'
  /// frames arriving together after a stall) is decided at once and voted
  /// after it; a third decision votes the oldest as it stands. Three
  /// decisions within 3T/4 take a stall of the inputs or of this channel of
  /// over 1.5 T, longer than the watchdog allows: a trip is due anyway.
  static constexpr std::size_t kPendingCapacity = 2U;
  std::array<PendingVote, kPendingCapacity> pending_{};
  std::size_t pending_count_{0U};

  EventRing<kEventRingCapacity> events_{};
  CycleRecord last_{};
  std::uint32_t voted_{0U};
};

/// Stable name of a PLC state ("run", "tripped", "fault", "startup").
[[nodiscard]] const char* state_name(PlcState s);

}  // namespace plc
