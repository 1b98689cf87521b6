/**
 * @file injector.hpp
 * @brief The pure logic of can-inject: a two-sided wire that forwards every
 * frame to the other side and, on a schedule or at random from a seed,
 * injects the faults of fault_spec.hpp per COB-ID. It never reads a clock
 * (time is passed in, microseconds, one monotonic base) and does no I/O, so
 * that it is deterministic given its configuration, the seed and the frames.
 *
 * Per received frame, in this order (each fault matches frames of its COB-IDs
 * in whichever direction they travel; standard identifiers only, an extended
 * frame is another identifier; error frames are never forwarded):
 *   1. bookkeeping on the frame as received: the per-COB-ID history (replay),
 *      the side each COB-ID travels to (insert), the pair trackers
 *      (forge-stale), the position before an enc-freeze;
 *   2. gates, the first that matches takes the frame: a flood in progress
 *      withholds frames that lose arbitration to it; drop, silence and
 *      silence-all drop it (fault list order); then the random draw;
 *   3. content, in fault list order: enc-* re-encode both frames of the axis'
 *      pair with can_protocol's encoder (valid inversion and CRC), flip,
 *      readdress (the re-addressed frame also goes back to its own side when
 *      frames of NEWCOB travel that way: one real bus reaches every node);
 *   4. extras, sent right after the frame: duplicate, replay (the frame seen N
 *      frames earlier), forge-stale (a pair with counter - 3 after the second
 *      half of a genuine pair); a frame held by reorder follows the next frame
 *      of its COB-ID;
 *   5. timing: reorder holds the frame and its extras; delay queues them for
 *      exactly +MS (several delays add up); otherwise they go out at once.
 * poll() sends what the schedule owes: released frames, insertions, flood
 * frames, error frames.
 *
 * Without +DURATION a fault takes one frame of each of its COB-IDs at or
 * after START (silence: one frame of each listed COB-ID; an encoder fault:
 * one pair, i.e. one normal and one inverted frame; silence-all: the next
 * frame), except enc-jump, which then lasts to the end. Windows are
 * [START, START + DURATION): a frame at START is inside, one at START +
 * DURATION is not.
 *
 * Flood: vcan has no arbitration (every frame is delivered, whatever its
 * identifier), so the injector emulates a saturated 1 Mbit/s bus that the
 * flood wins: during the flood it forwards no frame that would lose
 * arbitration to the flood's identifier (a standard frame with a higher
 * identifier; an extended one whose 11-bit base is the same or higher), in
 * either direction; such frames are withheld (lost), not queued.
 *
 * Logging: one LogEntry per injection event, not per frame: a window when it
 * closes (frames = the frames it affected), a one-frame fault when it took
 * its frame(s), an insertion or a forged pair when sent, each random
 * injection; finish() closes what is still open (and reports faults that
 * never triggered, with frames = 0).
 */
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "hal/can_frame.hpp"
#include "tests/inject/fault_spec.hpp"

namespace inject {

/// The two sides of the wire.
enum class Side : std::uint8_t {
  kRobot = 0U,  ///< --robot: encoders, handle (or channel A's link interface)
  kPlc = 1U,    ///< --plc: the PLC's STO halves (or channel B's link interface)
};

/// The other side.
[[nodiscard]] constexpr Side other_side(Side side) {
  return side == Side::kRobot ? Side::kPlc : Side::kRobot;
}

/// "robot" or "plc".
[[nodiscard]] const char* side_name(Side side);

/// One frame to send now.
struct Outgoing {
  Side to{Side::kPlc};  ///< the side to send it on
  hal::CanFrame frame{};
  /// True for a frame the injector made or repeated (duplicate, replay,
  /// forged, inserted, flood, error frame); false for a forwarded one
  /// (possibly delayed or modified).
  bool injected{false};
};

/// Most frames one call hands back; more due frames wait for the next poll().
inline constexpr std::size_t kMaxBatch = 16U;

/// The frames one call hands back, in sending order (fixed capacity).
class Batch {
 public:
  /// Append; false (and nothing appended) when full.
  bool push(const Outgoing& out);
  [[nodiscard]] std::size_t size() const { return count_; }
  [[nodiscard]] bool empty() const { return count_ == 0U; }
  [[nodiscard]] bool full() const { return count_ == kMaxBatch; }
  [[nodiscard]] const Outgoing& operator[](std::size_t i) const { return items_[i]; }
  [[nodiscard]] const Outgoing* begin() const { return items_.data(); }
  [[nodiscard]] const Outgoing* end() const { return items_.data() + count_; }

 private:
  std::array<Outgoing, kMaxBatch> items_{};
  std::size_t count_{0U};
};

/// One injection event.
struct LogEntry {
  std::uint64_t t_mono_us{0U};       ///< the event, or the first frame it affected
  std::uint64_t t_last_mono_us{0U};  ///< the last frame it affected (= t_mono_us when one)
  std::string fault;                 ///< kind name: "drop", "flood", ...
  std::string cob_id;                ///< "0x103"; "0x103,0x104"; "all"; an error frame's class bits
  std::string detail;                ///< what was done, in words
  std::uint32_t frames{0U};          ///< frames affected (dropped, changed, sent)
  std::string spec;                  ///< the fault word, or "random"
  std::string to;                    ///< side of the affected frames: "plc", "robot" or ""
};

/// What the injector did, since its construction.
struct Counters {
  std::uint64_t received_from_robot{0U};
  std::uint64_t received_from_plc{0U};
  std::uint64_t forwarded_robot_to_plc{0U};  ///< forwarded frames sent on the PLC side
  std::uint64_t forwarded_plc_to_robot{0U};  ///< forwarded frames sent on the robot side
  std::uint64_t dropped{0U};                 ///< by drop, silence, silence-all, random drop
  std::uint64_t withheld_by_flood{0U};       ///< lost arbitration to a flood
  std::uint64_t delayed{0U};                 ///< frames held by delay
  std::uint64_t reordered{0U};               ///< frames held by reorder
  std::uint64_t modified{0U};                ///< frames changed (flip, readdress, enc-*)
  std::uint64_t injected{0U};                ///< extra frames sent (error frames included)
  std::uint64_t error_frames_sent{0U};
  std::uint64_t error_frames_received{0U};  ///< received error frames (never forwarded)
};

/// Everything the injector is given.
struct InjectorConfig {
  std::vector<FaultSpec> faults;
  /// Monotonic time of the fault time origin (start + --start-delay-s); no
  /// fault and no random draw acts on anything before it.
  std::uint64_t origin_us{0U};
  std::uint64_t seed{1U};   ///< random mode's seed
  double random_rate{0.0};  ///< probability per forwarded frame, 0..1
  std::vector<RandomKind> random_kinds{default_random_kinds()};
};

/// "never" for next_due_us().
inline constexpr std::uint64_t kNever = std::numeric_limits<std::uint64_t>::max();

/// The wire with faults (see the file comment).
class Injector {
 public:
  explicit Injector(InjectorConfig config);
  ~Injector();
  Injector(const Injector&) = delete;
  Injector& operator=(const Injector&) = delete;
  Injector(Injector&&) noexcept;
  Injector& operator=(Injector&&) noexcept;

  /**
   * @brief Take one frame received on @p from at @p now_us.
   * @return the frames to send now (on the other side, extras included); more
   * than kMaxBatch, or anything due later, comes from poll()
   */
  [[nodiscard]] Batch on_frame(const hal::CanFrame& frame, Side from, std::uint64_t now_us);

  /**
   * @brief Advance time to @p now_us: released delayed frames, insertions,
   * flood and error frames due by then, at most kMaxBatch of them (call
   * again while next_due_us() <= now); closes windows that ended (log).
   */
  [[nodiscard]] Batch poll(std::uint64_t now_us);

  /// When poll() has something to do next (kNever: nothing scheduled).
  [[nodiscard]] std::uint64_t next_due_us() const;

  /// Close every fault still open or never triggered (log entries); call once at the end.
  void finish(std::uint64_t now_us);

  /// The log entries made since the last call, oldest first.
  [[nodiscard]] std::vector<LogEntry> take_log();

  [[nodiscard]] const Counters& counters() const;

  /// Frames waiting in the delay queue or held by reorder.
  [[nodiscard]] std::size_t waiting() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A frame as candump writes it: `103#ECF717002EFB07EC`, `12345678#..`
/// (extended), `103#R` (remote), `103##0..` (FD), `20000040#..` (error frame).
[[nodiscard]] std::string frame_text(const hal::CanFrame& frame);

}  // namespace inject
