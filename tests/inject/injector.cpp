/**
 * @file injector.cpp
 * @brief The fault injector's logic (see injector.hpp for the rules).
 */
#include "tests/inject/injector.hpp"

#include <algorithm>
#include <cstdio>
#include <deque>
#include <map>
#include <utility>

#include "can_protocol/crc8.hpp"
#include "can_protocol/icd.hpp"
#include "tests/inject/random_source.hpp"

namespace inject {
namespace {

/// A flood or error-frame window that poll() reaches this much late skips
/// the slots older than this (counted as missed) instead of bursting them.
constexpr std::uint64_t kMaxCatchUpUs = 50000U;
/// Frames of one COB-ID remembered for replay (N back, plus the current one).
constexpr std::size_t kHistoryDepth = kMaxReplayDepth + 1U;
/// Error frames have this payload length (as SocketCAN's CAN_ERR_DLC).
constexpr std::uint8_t kErrorFrameDlc = 8U;
constexpr std::uint8_t kFloodDlc = 8U;
/// Counter of a forged stale pair: the genuine counter minus this.
constexpr std::uint8_t kStaleBack = 3U;
constexpr std::uint32_t kErrFlag = 0x20000000U;  // CAN_ERR_FLAG, for the log's text
/// An encoder window whose last pair began inside it waits this long past its
/// end for the pair's second half before it is logged (longer than any SRVT).
constexpr std::uint64_t kPartnerGraceUs = 20000U;

bool is_standard(const hal::CanFrame& f) {
  return (f.flags & (hal::kFlagExtended | hal::kFlagError)) == 0U;
}

/// Would @p f lose arbitration to a standard frame with identifier @p flood_id?
bool loses_to(const hal::CanFrame& f, std::uint16_t flood_id) {
  if ((f.flags & hal::kFlagError) != 0U) {
    return false;
  }
  if ((f.flags & hal::kFlagExtended) != 0U) {
    return (f.id >> 18U) >= flood_id;  // same base: the standard frame wins (IDE bit)
  }
  return f.id > flood_id;
}

std::string seconds_text(std::uint64_t us) {
  std::array<char, 48> buf{};
  (void)std::snprintf(buf.data(), buf.size(), "%llu.%06llu",
                      static_cast<unsigned long long>(us / 1000000U),
                      static_cast<unsigned long long>(us % 1000000U));
  return std::string(buf.data());
}

std::string ms_text(std::uint64_t us) {
  std::array<char, 48> buf{};
  (void)std::snprintf(buf.data(), buf.size(), "%llu.%03llu",
                      static_cast<unsigned long long>(us / 1000U),
                      static_cast<unsigned long long>(us % 1000U));
  return std::string(buf.data());
}

std::int32_t saturate32(std::int64_t v) {
  return static_cast<std::int32_t>(std::clamp<std::int64_t>(
      v, std::numeric_limits<std::int32_t>::min(), std::numeric_limits<std::int32_t>::max()));
}

std::int16_t saturate16(std::int64_t v) {
  return static_cast<std::int16_t>(std::clamp<std::int64_t>(
      v, std::numeric_limits<std::int16_t>::min(), std::numeric_limits<std::int16_t>::max()));
}

/// The counter byte of an SRDO frame as the normal frame carries it.
std::uint8_t srdo_counter(const hal::CanFrame& f, bool is_normal) {
  const std::uint8_t c = f.data[f.len - 2U];
  return is_normal ? c : static_cast<std::uint8_t>(~c);
}

/**
 * @brief Follows one SRDO's frames as received and says when a frame
 * completes a pair (the other half, same counter, came before it).
 */
class PairTracker {
 public:
  /// Take a frame of the object; true when it completes a pair.
  bool observe(const hal::CanFrame& f, std::uint16_t normal_id) {
    const bool is_normal = f.id == normal_id;
    if (f.len < 2U || f.len > hal::kClassicMaxPayload) {
      pending_ = false;
      return false;
    }
    const std::uint8_t c = srdo_counter(f, is_normal);
    if (is_normal) {
      last_normal_ = f;
      have_normal_ = true;
    }
    if (pending_ && pending_normal_ != is_normal && counter_ == c) {
      pending_ = false;
      return have_normal_;
    }
    pending_ = true;
    pending_normal_ = is_normal;
    counter_ = c;
    return false;
  }
  [[nodiscard]] const hal::CanFrame& last_normal() const { return last_normal_; }

 private:
  bool pending_{false};
  bool pending_normal_{false};
  std::uint8_t counter_{0U};
  bool have_normal_{false};
  hal::CanFrame last_normal_{};
};

/// The decision for one pair of an encoder fault, shared by its two halves.
struct PairDecision {
  bool valid{false};
  bool normal_half{false};
  std::uint8_t counter{0U};
  bool apply{false};
};

/// A forged pair with the counter of @p genuine minus kStaleBack, built with
/// can_protocol's encoders (valid inversion, valid CRC over the COB-ID).
canp::FramePair forge_stale(const hal::CanFrame& genuine) {
  const auto id = static_cast<std::uint16_t>(genuine.id);
  const auto stale = static_cast<std::uint8_t>(genuine.data[genuine.len - 2U] - kStaleBack);
  canp::FramePair pair;
  if (genuine.len == canp::kEncoderDlc && id >= canp::kFirstEncoderCobId &&
      id < canp::kHandleCobId) {
    canp::EncoderSample s = canp::decode_encoder(genuine.data.data());
    s.counter = stale;
    const std::size_t axis = static_cast<std::size_t>(id - canp::kFirstEncoderCobId) / 2U + 1U;
    if (canp::encode_encoder(axis, s, pair)) {
      return pair;
    }
  }
  if (id == canp::kHandleCobId && genuine.len == canp::kHandleDlc) {
    if (const auto decoded = canp::decode_handle(genuine.data.data())) {
      canp::HandleSample h = decoded.value();
      h.counter = stale;
      canp::encode_handle(h, pair);
      return pair;
    }
  }
  if (id == canp::kStoCobId && genuine.len == canp::kStoDlc) {
    canp::StoSample s = canp::decode_sto(genuine.data.data());
    s.counter = stale;
    canp::encode_sto(s, pair);
    return pair;
  }
  // Any other layout (a handle with invalid content, an unusual length): the
  // same fields, the counter replaced, the CRC recomputed.
  pair.normal = genuine;
  pair.normal.data[genuine.len - 2U] = stale;
  const std::uint8_t crc_at = static_cast<std::uint8_t>(genuine.len - 1U);
  pair.normal.data[crc_at] = canp::icd_crc(id, pair.normal.data.data(), crc_at);
  pair.inverted = canp::invert(pair.normal);
  return pair;
}

/// The state of one fault word.
struct FaultState {
  FaultSpec spec;
  std::uint64_t start_abs{0U};
  std::uint64_t end_abs{kNever};  ///< window end (exclusive); kNever: none
  bool one_shot{false};           ///< one frame of each COB-ID (see injector.hpp)
  std::vector<bool> shot;         ///< one-shot: which COB-IDs took their frame
  bool done{false};               ///< an event kind (reorder, forge, insert, error frame) happened
  bool logged{false};

  std::uint32_t frames{0U};
  std::uint32_t skipped{0U};  ///< matched but not applicable
  bool any{false};
  std::uint64_t first_us{0U};
  std::uint64_t last_us{0U};
  Side to{Side::kPlc};
  bool to_known{false};
  std::string example;  ///< the first affected frame, before -> after

  // enc-*: the pair decisions and enc-freeze's held position.
  PairDecision decision{};
  bool pair_taken{false};
  bool have_before{false};
  std::int32_t before_urad{0};
  bool have_held{false};
  std::int32_t held_urad{0};

  // forge-stale
  PairTracker tracker{};
  bool pair_completed{false};  ///< the frame being processed completed a pair

  // flood, error-frame windows
  std::uint64_t next_us{0U};
  std::uint64_t missed{0U};
  std::uint64_t withheld{0U};
  std::uint32_t sequence{0U};

  // readdress: frames also sent to the side frames of NEWCOB travel to
  std::uint32_t mirrored{0U};

  [[nodiscard]] bool windowed() const { return spec.duration_us.has_value(); }
  [[nodiscard]] bool is(FaultKind k) const { return spec.kind == k; }
  [[nodiscard]] bool is_encoder() const {
    return is(FaultKind::kEncFreeze) || is(FaultKind::kEncJump) || is(FaultKind::kEncVelocity) ||
           is(FaultKind::kEncRange);
  }
  [[nodiscard]] bool in_window(std::uint64_t t) const { return t >= start_abs && t < end_abs; }
  /// When a window's log entry is due: its end, or a little later while the
  /// second half of a pair that began inside it may still come.
  [[nodiscard]] std::uint64_t log_due_us() const {
    const bool awaiting = is_encoder() && decision.valid && decision.apply;
    return awaiting ? end_abs + kPartnerGraceUs : end_abs;
  }
  [[nodiscard]] bool all_shot() const {
    return std::all_of(shot.begin(), shot.end(), [](bool b) { return b; });
  }
};

/// Frames held by a reorder until the next frame of their COB-ID.
struct Holder {
  std::uint32_t cob_id{0U};
  std::vector<Outgoing> frames;
  std::size_t fault{0U};  ///< index of the reorder fault; kRandomHolder for random mode
  std::uint64_t since_us{0U};
};
constexpr std::size_t kRandomHolder = static_cast<std::size_t>(-1);

/// What the random draw decided for one frame.
struct RandomChoice {
  bool active{false};
  RandomKindId id{RandomKindId::kDrop};
  std::uint64_t param{0U};  ///< delay us, replay N
  std::uint8_t byte{0U};
  std::uint8_t bit{0U};
};

std::string join_cobs(const std::vector<std::uint16_t>& ids) {
  std::string s;
  for (const std::uint16_t id : ids) {
    if (!s.empty()) {
      s += ",";
    }
    s += cob_text(id);
  }
  return s;
}

/// What a fault does, in words, for the log.
std::string action_text(const FaultState& fs) {
  const FaultSpec& s = fs.spec;
  switch (s.kind) {
    case FaultKind::kDrop:
      return "dropped";
    case FaultKind::kDelay:
      return "held " + ms_text(s.delay_us) + " ms, then forwarded";
    case FaultKind::kDuplicate:
      return "forwarded and sent a second time right after";
    case FaultKind::kReplay:
      return "forwarded, then sent the frame of the COB-ID seen " + std::to_string(s.replay_depth) +
             " frame(s) earlier";
    case FaultKind::kReorder:
      return "held one frame and sent it after the next frame of its COB-ID";
    case FaultKind::kFlip:
      return "flipped bit " + std::to_string(s.bit_index) + " of byte " +
             std::to_string(s.byte_index);
    case FaultKind::kForgeStale:
      return "sent a forged pair (valid inversion and CRC, counter - 3) right after the genuine "
             "pair";
    case FaultKind::kReaddress:
      return "sent with COB-ID " + cob_text(s.new_cob_id) + " instead (payload untouched)" +
             (fs.mirrored > 0U
                  ? "; " + std::to_string(fs.mirrored) + " also sent back on the side where " +
                        cob_text(s.new_cob_id) + " travels"
                  : "");
    case FaultKind::kInsert:
      return "inserted " + frame_text(s.frame) + " on the " + side_name(fs.to) + " side";
    case FaultKind::kSilence:
      return "dropped (silenced producer)";
    case FaultKind::kSilenceAll:
      return "dropped every frame, both ways (silent bus)";
    case FaultKind::kFlood: {
      std::array<char, 32> rate{};
      (void)std::snprintf(rate.data(), rate.size(), "%.3f", s.rate_hz);
      return "flood of " + cob_text(s.cob_ids[0]) + " at " + rate.data() + " Hz on the plc side; " +
             std::to_string(fs.withheld) + " frame(s) that lose arbitration to it withheld" +
             (fs.missed > 0U ? "; " + std::to_string(fs.missed) + " slot(s) missed (late poll)"
                             : "");
    }
    case FaultKind::kErrorFrame:
      return "error frame(s) class " + error_class_text(s.error_class) + " (can_id " +
             cob_text(kErrFlag | s.error_class) + ", DLC 8) on the plc side" +
             (fs.windowed() ? ", every 1 ms" : "");
    case FaultKind::kEncFreeze:
      return "re-encoded both frames of axis " + std::to_string(s.axis) +
             " with the position held at " +
             (fs.have_held ? std::to_string(fs.held_urad) + " urad" : "its value at START");
    case FaultKind::kEncJump:
      return "re-encoded both frames of axis " + std::to_string(s.axis) +
             " with the position offset by " + std::to_string(s.position_urad) + " urad";
    case FaultKind::kEncVelocity:
      return "re-encoded both frames of axis " + std::to_string(s.axis) +
             " with the velocity offset by " + std::to_string(s.velocity_mrad_s) + " mrad/s";
    case FaultKind::kEncRange:
      return "re-encoded both frames of axis " + std::to_string(s.axis) +
             " with the position set to " + std::to_string(s.position_urad) + " urad";
  }
  return "?";
}

}  // namespace

const char* side_name(Side side) {
  return side == Side::kRobot ? "robot" : "plc";
}

bool Batch::push(const Outgoing& out) {
  if (count_ == kMaxBatch) {
    return false;
  }
  items_[count_] = out;
  ++count_;
  return true;
}

std::string frame_text(const hal::CanFrame& f) {
  std::array<char, 16> id{};
  if ((f.flags & hal::kFlagError) != 0U) {
    (void)std::snprintf(id.data(), id.size(), "%08X", static_cast<unsigned>(f.id | kErrFlag));
  } else if ((f.flags & hal::kFlagExtended) != 0U) {
    (void)std::snprintf(id.data(), id.size(), "%08X", static_cast<unsigned>(f.id));
  } else {
    (void)std::snprintf(id.data(), id.size(), "%03X", static_cast<unsigned>(f.id));
  }
  std::string s(id.data());
  s += '#';
  if ((f.flags & hal::kFlagFd) != 0U) {
    const unsigned fd_flags = ((f.flags & hal::kFlagFdBrs) != 0U ? 1U : 0U) |
                              ((f.flags & hal::kFlagFdEsi) != 0U ? 2U : 0U);
    s += '#';
    s += static_cast<char>('0' + fd_flags);
  } else if ((f.flags & hal::kFlagRemote) != 0U) {
    s += 'R';
    return s;
  }
  static constexpr char kHex[] = "0123456789ABCDEF";
  for (std::uint8_t i = 0U; i < f.len && i < hal::kMaxPayload; ++i) {
    s += kHex[f.data[i] >> 4U];
    s += kHex[f.data[i] & 0x0FU];
  }
  return s;
}

struct Injector::Impl {
  explicit Impl(InjectorConfig c) : config(std::move(c)), rng(config.seed) {
    for (const FaultSpec& spec : config.faults) {
      FaultState fs;
      fs.spec = spec;
      fs.start_abs = config.origin_us + spec.start_us;
      if (spec.duration_us) {
        fs.end_abs = fs.start_abs + *spec.duration_us;
      }
      const bool event_kind = spec.kind == FaultKind::kReorder ||
                              spec.kind == FaultKind::kForgeStale ||
                              spec.kind == FaultKind::kInsert || spec.kind == FaultKind::kFlood ||
                              spec.kind == FaultKind::kErrorFrame;
      fs.one_shot = !spec.duration_us && !event_kind && spec.kind != FaultKind::kEncJump;
      if (fs.one_shot) {
        fs.shot.assign(spec.kind == FaultKind::kSilenceAll ? 1U : spec.cob_ids.size(), false);
      }
      fs.next_us = fs.start_abs;
      faults.push_back(std::move(fs));
    }
  }

  InjectorConfig config;
  std::vector<FaultState> faults;
  RandomSource rng;
  std::map<std::uint32_t, std::deque<hal::CanFrame>> history;
  std::map<std::uint32_t, Side> travels_to;
  std::multimap<std::uint64_t, Outgoing> queue;
  std::vector<Holder> holders;
  std::vector<LogEntry> log;
  Counters counters;
  bool mirror_pending{false};  ///< the frame being processed goes back to its side too

  // ------------------------------------------------------------ logging
  void log_fault(FaultState& fs, const std::string& note) {
    LogEntry e;
    e.fault = fault_kind_name(fs.spec.kind);
    e.spec = fs.spec.text;
    if (fs.is(FaultKind::kSilenceAll)) {
      e.cob_id = "all";
    } else if (fs.is(FaultKind::kErrorFrame)) {
      e.cob_id = cob_text(kErrFlag | fs.spec.error_class);
    } else {
      e.cob_id = join_cobs(fs.spec.cob_ids);
    }
    e.frames = fs.frames;
    e.t_mono_us = fs.any ? fs.first_us : fs.start_abs;
    e.t_last_mono_us = fs.any ? fs.last_us : e.t_mono_us;
    e.to = fs.to_known ? side_name(fs.to) : "";
    std::string d = action_text(fs);
    if (fs.windowed()) {
      d += "; window " + seconds_text(fs.spec.start_us) + " s + " +
           seconds_text(*fs.spec.duration_us) + " s";
    } else if (fs.is(FaultKind::kEncJump)) {
      d += "; from " + seconds_text(fs.spec.start_us) + " s on";
    } else {
      d += "; at or after " + seconds_text(fs.spec.start_us) + " s";
    }
    if (fs.skipped > 0U) {
      d += "; " + std::to_string(fs.skipped) + " matching frame(s) not applicable" +
           (fs.is(FaultKind::kFlip)     ? " (shorter than BYTE + 1, or remote)"
            : fs.is(FaultKind::kReplay) ? " (fewer than N earlier frames)"
            : fs.is_encoder()           ? " (not an 8-byte data frame)"
                                        : "");
    }
    if (!fs.example.empty()) {
      d += "; first: " + fs.example;
    }
    if (!note.empty()) {
      d += "; " + note;
    }
    e.detail = std::move(d);
    log.push_back(std::move(e));
    fs.logged = true;
  }

  void log_random(const RandomChoice& rc, const hal::CanFrame& f, Side to, std::uint64_t t,
                  const std::string& what) {
    LogEntry e;
    e.t_mono_us = t;
    e.t_last_mono_us = t;
    e.fault = random_kind_name(rc.id);
    e.cob_id = cob_text(f.id);
    e.frames = 1U;
    e.spec = "random";
    e.to = side_name(to);
    e.detail = what + " (random mode, seed " + std::to_string(config.seed) + ")";
    log.push_back(std::move(e));
  }

  /// A fault took a frame (index @p idx of its COB-IDs).
  void hit(FaultState& fs, std::size_t idx, std::uint64_t t, Side to, const std::string& example) {
    ++fs.frames;
    if (!fs.any) {
      fs.any = true;
      fs.first_us = t;
      fs.example = example;
      fs.to = to;
      fs.to_known = true;
    }
    fs.last_us = t;
    if (fs.one_shot && idx < fs.shot.size()) {
      fs.shot[idx] = true;
      if (fs.all_shot() && !fs.logged) {
        log_fault(fs, "");
      }
    }
  }

  /// Close windows that ended by @p now (their log entries).
  void advance(std::uint64_t now) {
    for (FaultState& fs : faults) {
      if (fs.logged || !fs.windowed() || now < fs.log_due_us()) {
        continue;
      }
      if ((fs.is(FaultKind::kFlood) || fs.is(FaultKind::kErrorFrame)) && fs.next_us < fs.end_abs) {
        continue;  // poll() has not sent all of the window yet
      }
      log_fault(fs, "");
    }
  }

  // ------------------------------------------------------------ sending
  void count(const Outgoing& o) {
    if (o.injected) {
      ++counters.injected;
      if ((o.frame.flags & hal::kFlagError) != 0U) {
        ++counters.error_frames_sent;
      }
    } else if (o.to == Side::kPlc) {
      ++counters.forwarded_robot_to_plc;
    } else {
      ++counters.forwarded_plc_to_robot;
    }
  }

  /// Into the batch, or (full) into the queue for the next poll at @p now.
  void send_now(Batch& out, const Outgoing& o, std::uint64_t now) {
    if (out.push(o)) {
      count(o);
    } else {
      queue.emplace(now, o);
    }
  }

  // ------------------------------------------------------------ matching
  /// Index of @p f's COB-ID in the fault's list if the fault acts on it at @p t.
  [[nodiscard]] static bool match(const FaultState& fs, const hal::CanFrame& f, std::uint64_t t,
                                  std::size_t& idx) {
    if (!fs.in_window(t) || fs.done || (fs.logged && !fs.windowed())) {
      return false;
    }
    if (fs.is(FaultKind::kSilenceAll)) {
      idx = 0U;
      return (f.flags & hal::kFlagError) == 0U && !(fs.one_shot && fs.shot[0]);
    }
    if (!is_standard(f)) {
      return false;
    }
    for (std::size_t i = 0U; i < fs.spec.cob_ids.size(); ++i) {
      if (f.id == fs.spec.cob_ids[i]) {
        idx = i;
        return !(fs.one_shot && fs.shot[i]);
      }
    }
    return false;
  }

  // ------------------------------------------------------------ bookkeeping
  void record(const hal::CanFrame& f, Side to, std::uint64_t t) {
    for (FaultState& fs : faults) {
      fs.pair_completed = false;
    }
    if (!is_standard(f)) {
      return;
    }
    std::deque<hal::CanFrame>& h = history[f.id];
    h.push_back(f);
    if (h.size() > kHistoryDepth) {
      h.pop_front();
    }
    travels_to[f.id] = to;
    for (FaultState& fs : faults) {
      const std::uint16_t normal = fs.spec.cob_ids.empty() ? std::uint16_t{0U} : fs.spec.cob_ids[0];
      if (fs.is(FaultKind::kForgeStale) && (f.id == normal || f.id == normal + 1U)) {
        fs.pair_completed = fs.tracker.observe(f, normal);
      }
      if (fs.is(FaultKind::kEncFreeze) && f.id == normal && f.len == canp::kEncoderDlc &&
          f.flags == 0U && t < fs.start_abs) {
        fs.before_urad = canp::decode_encoder(f.data.data()).position_urad;
        fs.have_before = true;
      }
    }
  }

  // ------------------------------------------------------------ random mode
  RandomChoice draw(const hal::CanFrame& f) {
    RandomChoice rc;
    if (config.random_rate <= 0.0 || config.random_kinds.empty()) {
      return rc;
    }
    if (rng.uniform() >= config.random_rate) {
      return rc;
    }
    const RandomKind& k = config.random_kinds[rng.below(config.random_kinds.size())];
    rc.id = k.id;
    rc.active = true;
    switch (k.id) {
      case RandomKindId::kDelay:
        rc.param = k.param != 0U
                       ? k.param
                       : kRandomDelayMinUs + rng.below(kRandomDelayMaxUs - kRandomDelayMinUs + 1U);
        break;
      case RandomKindId::kReplay:
        rc.param = k.param;
        break;
      case RandomKindId::kFlip:
        if (f.len == 0U || (f.flags & hal::kFlagRemote) != 0U) {
          rc.active = false;  // nothing to flip
        } else {
          rc.byte = static_cast<std::uint8_t>(rng.below(f.len));
          rc.bit = static_cast<std::uint8_t>(rng.below(8U));
        }
        break;
      case RandomKindId::kDrop:
      case RandomKindId::kDuplicate:
      case RandomKindId::kReorder:
        break;
    }
    return rc;
  }

  // ------------------------------------------------------------ content
  /// enc-*: whether this frame's pair is affected (both halves decide alike).
  bool encoder_applies(FaultState& fs, const hal::CanFrame& f, std::uint64_t t) {
    const bool is_normal = f.id == fs.spec.cob_ids[0];
    const std::uint8_t c = srdo_counter(f, is_normal);
    PairDecision& d = fs.decision;
    if (d.valid && d.normal_half != is_normal && d.counter == c) {
      d.valid = false;
      return d.apply;
    }
    const bool apply = fs.in_window(t) && !(fs.one_shot && fs.pair_taken) && !fs.logged;
    if (apply && fs.one_shot) {
      fs.pair_taken = true;
    }
    d = PairDecision{true, is_normal, c, apply};
    return apply;
  }

  /// Re-encode @p f (a frame of the fault's axis) with the fault's content.
  std::string reencode(FaultState& fs, hal::CanFrame& f) {
    const bool is_normal = f.id == fs.spec.cob_ids[0];
    std::array<std::uint8_t, canp::kEncoderDlc> payload{};
    for (std::size_t i = 0U; i < payload.size(); ++i) {
      payload[i] = is_normal ? f.data[i] : static_cast<std::uint8_t>(~f.data[i]);
    }
    canp::EncoderSample s = canp::decode_encoder(payload.data());
    const std::int32_t before = s.position_urad;
    const std::int16_t before_v = s.velocity_mrad_s;
    switch (fs.spec.kind) {
      case FaultKind::kEncFreeze:
        if (!fs.have_held) {
          fs.held_urad = fs.have_before ? fs.before_urad : s.position_urad;
          fs.have_held = true;
        }
        s.position_urad = fs.held_urad;
        break;
      case FaultKind::kEncJump:
        s.position_urad =
            saturate32(static_cast<std::int64_t>(s.position_urad) + fs.spec.position_urad);
        break;
      case FaultKind::kEncVelocity:
        s.velocity_mrad_s =
            saturate16(static_cast<std::int64_t>(s.velocity_mrad_s) + fs.spec.velocity_mrad_s);
        break;
      default:  // kEncRange
        s.position_urad = fs.spec.position_urad;
        break;
    }
    canp::FramePair pair;
    const hal::CanFrame original = f;
    if (canp::encode_encoder(fs.spec.axis, s, pair)) {
      f = is_normal ? pair.normal : pair.inverted;
    }
    return frame_text(original) + " -> " + frame_text(f) + " (position " + std::to_string(before) +
           " -> " + std::to_string(s.position_urad) + " urad, velocity " +
           std::to_string(before_v) + " -> " + std::to_string(s.velocity_mrad_s) + " mrad/s)";
  }

  /// Content faults in list order, then a random flip. True when changed.
  bool transform(hal::CanFrame& cur, Side to, std::uint64_t t, const RandomChoice& rc) {
    bool changed = false;
    const hal::CanFrame received = cur;
    for (FaultState& fs : faults) {
      std::size_t idx = 0U;
      if (fs.is_encoder()) {
        if (!is_standard(received) ||
            (received.id != fs.spec.cob_ids[0] && received.id != fs.spec.cob_ids[1])) {
          continue;
        }
        if (received.len != canp::kEncoderDlc || received.flags != 0U) {
          if (fs.in_window(t)) {
            ++fs.skipped;
          }
          continue;
        }
        if (encoder_applies(fs, received, t)) {
          const std::string ex = reencode(fs, cur);
          hit(fs, received.id == fs.spec.cob_ids[0] ? 0U : 1U, t, to, ex);
          changed = true;
        }
        continue;
      }
      if (!(fs.is(FaultKind::kFlip) || fs.is(FaultKind::kReaddress)) ||
          !match(fs, received, t, idx)) {
        continue;
      }
      const std::string before = frame_text(cur);
      if (fs.is(FaultKind::kFlip)) {
        if (fs.spec.byte_index >= cur.len || (cur.flags & hal::kFlagRemote) != 0U) {
          ++fs.skipped;
          continue;
        }
        cur.data[fs.spec.byte_index] =
            static_cast<std::uint8_t>(cur.data[fs.spec.byte_index] ^ (1U << fs.spec.bit_index));
      } else {
        cur.id = fs.spec.new_cob_id;
        // On one real bus every node sees the re-addressed frame: when frames
        // of NEWCOB travel the other way, their receivers get it too.
        const auto known = travels_to.find(fs.spec.new_cob_id);
        if (known != travels_to.end() && known->second == other_side(to)) {
          mirror_pending = true;
          ++fs.mirrored;
        }
      }
      changed = true;
      hit(fs, idx, t, to, before + " -> " + frame_text(cur));
    }
    if (rc.active && rc.id == RandomKindId::kFlip) {
      const std::string before = frame_text(cur);
      cur.data[rc.byte] = static_cast<std::uint8_t>(cur.data[rc.byte] ^ (1U << rc.bit));
      log_random(rc, received, to, t,
                 "flipped bit " + std::to_string(rc.bit) + " of byte " + std::to_string(rc.byte) +
                     ": " + before + " -> " + frame_text(cur));
      changed = true;
    }
    return changed;
  }

  /// Duplicate, replay and forged pairs after the frame, into @p group.
  void extras(const hal::CanFrame& received, const hal::CanFrame& cur, Side to, std::uint64_t t,
              const RandomChoice& rc, std::vector<Outgoing>& group) {
    const auto replayed = [&](std::uint32_t n, hal::CanFrame& old) {
      if (!is_standard(received)) {
        return false;
      }
      const std::deque<hal::CanFrame>& h = history[received.id];
      if (h.size() <= n) {
        return false;
      }
      old = h[h.size() - 1U - n];
      return true;
    };
    for (FaultState& fs : faults) {
      std::size_t idx = 0U;
      if (fs.is(FaultKind::kDuplicate) && match(fs, received, t, idx)) {
        group.push_back(Outgoing{to, cur, true});
        hit(fs, idx, t, to, frame_text(cur));
      } else if (fs.is(FaultKind::kReplay) && match(fs, received, t, idx)) {
        hal::CanFrame old;
        if (replayed(fs.spec.replay_depth, old)) {
          group.push_back(Outgoing{to, old, true});
          hit(fs, idx, t, to, frame_text(received) + " then " + frame_text(old));
        } else if (fs.windowed()) {
          ++fs.skipped;  // a one-frame replay waits for a frame that has its history
        }
      } else if (fs.is(FaultKind::kForgeStale) && fs.pair_completed && !fs.done &&
                 t >= fs.start_abs) {
        const canp::FramePair forged = forge_stale(fs.tracker.last_normal());
        group.push_back(Outgoing{to, forged.normal, true});
        group.push_back(Outgoing{to, forged.inverted, true});
        fs.done = true;
        fs.frames = 2U;
        fs.any = true;
        fs.first_us = t;
        fs.last_us = t;
        fs.to = to;
        fs.to_known = true;
        fs.example = "genuine " + frame_text(fs.tracker.last_normal()) + ", forged " +
                     frame_text(forged.normal) + " " + frame_text(forged.inverted);
        log_fault(fs, "");
      }
    }
    if (!rc.active) {
      return;
    }
    if (rc.id == RandomKindId::kDuplicate) {
      group.push_back(Outgoing{to, cur, true});
      log_random(rc, received, to, t, "forwarded and sent a second time: " + frame_text(cur));
    } else if (rc.id == RandomKindId::kReplay) {
      hal::CanFrame old;
      if (replayed(static_cast<std::uint32_t>(rc.param), old)) {
        group.push_back(Outgoing{to, old, true});
        log_random(rc, received, to, t,
                   "forwarded, then sent the frame seen " + std::to_string(rc.param) +
                       " frame(s) earlier: " + frame_text(old));
      }
    }
  }

  /// Frames held by reorder for COB-ID @p id: appended to @p group (logged).
  void release_holders(std::uint32_t id, std::uint64_t t, std::vector<Outgoing>& group) {
    for (auto it = holders.begin(); it != holders.end();) {
      if (it->cob_id != id) {
        ++it;
        continue;
      }
      group.insert(group.end(), it->frames.begin(), it->frames.end());
      if (it->fault != kRandomHolder) {
        FaultState& fs = faults[it->fault];
        fs.last_us = t;
        log_fault(fs, "released " + seconds_text(t - it->since_us) + " s later");
      }
      it = holders.erase(it);
    }
  }

  // ------------------------------------------------------------ one frame
  Batch on_frame(const hal::CanFrame& frame, Side from, std::uint64_t t) {
    advance(t);
    Batch out;
    if ((frame.flags & hal::kFlagError) != 0U) {
      ++counters.error_frames_received;  // a wire carries no error frames as frames
      return out;
    }
    if (from == Side::kRobot) {
      ++counters.received_from_robot;
    } else {
      ++counters.received_from_plc;
    }
    const Side to = other_side(from);
    record(frame, to, t);
    std::vector<Outgoing> group;
    if (t < config.origin_us) {
      send_now(out, Outgoing{to, frame, false}, t);
      return out;
    }

    // Gates.
    bool gone = false;
    for (FaultState& fs : faults) {
      if (fs.is(FaultKind::kFlood) && fs.in_window(t) && loses_to(frame, fs.spec.cob_ids[0])) {
        ++fs.withheld;
        ++counters.withheld_by_flood;
        gone = true;
        break;
      }
    }
    for (std::size_t i = 0U; !gone && i < faults.size(); ++i) {
      FaultState& fs = faults[i];
      std::size_t idx = 0U;
      if ((fs.is(FaultKind::kDrop) || fs.is(FaultKind::kSilence) ||
           fs.is(FaultKind::kSilenceAll)) &&
          match(fs, frame, t, idx)) {
        ++counters.dropped;
        hit(fs, idx, t, to, frame_text(frame));
        gone = true;
      }
    }
    RandomChoice rc;
    if (!gone) {
      rc = draw(frame);
      if (rc.active && rc.id == RandomKindId::kDrop) {
        ++counters.dropped;
        log_random(rc, frame, to, t, "dropped " + frame_text(frame));
        gone = true;
      }
    }
    if (gone) {
      release_holders(frame.id, t, group);  // the slot of "the next frame" has passed
      for (const Outgoing& o : group) {
        send_now(out, o, t);
      }
      return out;
    }

    // Content, extras, held frames of the same COB-ID.
    hal::CanFrame cur = frame;
    mirror_pending = false;
    if (transform(cur, to, t, rc)) {
      ++counters.modified;
    }
    group.push_back(Outgoing{to, cur, false});
    if (mirror_pending) {
      group.push_back(Outgoing{from, cur, true});
    }
    extras(frame, cur, to, t, rc, group);
    release_holders(frame.id, t, group);

    // Timing.
    std::uint64_t delay_us = 0U;
    bool hold = false;
    std::size_t hold_fault = kRandomHolder;
    for (std::size_t i = 0U; i < faults.size(); ++i) {
      FaultState& fs = faults[i];
      std::size_t idx = 0U;
      if (fs.is(FaultKind::kDelay) && match(fs, frame, t, idx)) {
        delay_us += fs.spec.delay_us;
        hit(fs, idx, t, to, frame_text(cur) + " until +" + ms_text(fs.spec.delay_us) + " ms");
      } else if (fs.is(FaultKind::kReorder) && !hold && match(fs, frame, t, idx)) {
        hold = true;
        hold_fault = i;
        fs.done = true;
        fs.frames = 1U;
        fs.any = true;
        fs.first_us = t;
        fs.to = to;
        fs.to_known = true;
        fs.example = frame_text(cur);
      }
    }
    if (rc.active && rc.id == RandomKindId::kDelay) {
      delay_us += rc.param;
      log_random(rc, frame, to, t, "held " + ms_text(rc.param) + " ms: " + frame_text(cur));
    }
    if (rc.active && rc.id == RandomKindId::kReorder && !hold) {
      hold = true;
      log_random(rc, frame, to, t,
                 "held " + frame_text(cur) + " until after the next frame of its COB-ID");
    }
    if (hold) {
      ++counters.reordered;
      holders.push_back(Holder{frame.id, std::move(group), hold_fault, t});
    } else if (delay_us > 0U) {
      for (const Outgoing& o : group) {
        ++counters.delayed;
        queue.emplace(t + delay_us, o);
      }
    } else {
      for (const Outgoing& o : group) {
        send_now(out, o, t);
      }
    }
    return out;
  }

  // ------------------------------------------------------------ schedule
  /// Skip the slots of a periodic window more than kMaxCatchUpUs behind @p now.
  static void catch_up(FaultState& fs, std::uint64_t period_us, std::uint64_t now) {
    if (now > fs.next_us + kMaxCatchUpUs) {
      const std::uint64_t behind = (now - kMaxCatchUpUs - fs.next_us) / period_us;
      fs.missed += behind;
      fs.next_us += behind * period_us;
    }
  }

  void generate(std::uint64_t now) {
    for (FaultState& fs : faults) {
      if (fs.logged || now < fs.start_abs) {
        continue;
      }
      if (fs.is(FaultKind::kInsert) && !fs.done) {
        const std::uint32_t id = fs.spec.frame.id;
        const auto known = travels_to.find(id);
        fs.to = known != travels_to.end() ? known->second : Side::kPlc;
        fs.to_known = true;
        queue.emplace(fs.start_abs, Outgoing{fs.to, fs.spec.frame, true});
        fs.done = true;
        fs.frames = 1U;
        fs.any = true;
        fs.first_us = now;
        fs.last_us = now;
        log_fault(fs, "");
      } else if (fs.is(FaultKind::kFlood)) {
        catch_up(fs, fs.spec.period_us, now);
        while (fs.next_us < fs.end_abs && fs.next_us <= now) {
          hal::CanFrame f;
          f.id = fs.spec.cob_ids[0];
          f.len = kFloodDlc;
          for (std::size_t b = 0U; b < 4U; ++b) {
            f.data[b] = static_cast<std::uint8_t>((fs.sequence >> (8U * b)) & 0xFFU);
          }
          ++fs.sequence;
          queue.emplace(fs.next_us, Outgoing{Side::kPlc, f, true});
          hit(fs, 0U, fs.next_us, Side::kPlc, frame_text(f));
          fs.next_us += fs.spec.period_us;
        }
      } else if (fs.is(FaultKind::kErrorFrame) && !fs.done) {
        hal::CanFrame f;
        f.id = fs.spec.error_class;
        f.flags = hal::kFlagError;
        f.len = kErrorFrameDlc;
        if (!fs.windowed()) {
          queue.emplace(fs.start_abs, Outgoing{Side::kPlc, f, true});
          hit(fs, 0U, now, Side::kPlc, frame_text(f));
          fs.done = true;
          log_fault(fs, "");
          continue;
        }
        catch_up(fs, kErrorFramePeriodUs, now);
        while (fs.next_us < fs.end_abs && fs.next_us <= now) {
          queue.emplace(fs.next_us, Outgoing{Side::kPlc, f, true});
          hit(fs, 0U, fs.next_us, Side::kPlc, frame_text(f));
          fs.next_us += kErrorFramePeriodUs;
        }
      }
    }
  }

  Batch poll(std::uint64_t now) {
    generate(now);
    Batch out;
    while (!queue.empty() && queue.begin()->first <= now && !out.full()) {
      send_now(out, queue.begin()->second, now);
      queue.erase(queue.begin());
    }
    advance(now);
    return out;
  }

  [[nodiscard]] std::uint64_t next_due() const {
    std::uint64_t m = queue.empty() ? kNever : queue.begin()->first;
    for (const FaultState& fs : faults) {
      if (fs.logged) {
        continue;
      }
      if ((fs.is(FaultKind::kInsert) || fs.is(FaultKind::kErrorFrame)) && !fs.done &&
          !fs.windowed()) {
        m = std::min(m, fs.start_abs);
      }
      if ((fs.is(FaultKind::kFlood) || fs.is(FaultKind::kErrorFrame)) && fs.windowed() &&
          fs.next_us < fs.end_abs) {
        m = std::min(m, fs.next_us);
      }
      if (fs.windowed()) {
        m = std::min(m, fs.log_due_us());
      }
    }
    return m;
  }

  void finish(std::uint64_t now) {
    for (FaultState& fs : faults) {
      if (fs.logged) {
        continue;
      }
      std::string note;
      const bool held = std::any_of(holders.begin(), holders.end(), [&](const Holder& h) {
        return h.fault != kRandomHolder && &faults[h.fault] == &fs;
      });
      if (now < fs.start_abs) {
        note = "not reached: the injector stopped before START";
      } else if (held) {
        note = "the held frame was never released: no next frame of its COB-ID came";
      } else if (fs.windowed() && now < fs.end_abs) {
        note = "the injector stopped before the window ended";
      } else if (fs.is(FaultKind::kEncJump) && !fs.windowed()) {
        note = "until the injector stopped";
      } else if (!fs.any) {
        note = "not triggered: no matching frame came";
      } else {
        note = "incomplete when the injector stopped";
      }
      log_fault(fs, note);
    }
  }
};

Injector::Injector(InjectorConfig config) : impl_(std::make_unique<Impl>(std::move(config))) {}
Injector::~Injector() = default;
Injector::Injector(Injector&&) noexcept = default;
Injector& Injector::operator=(Injector&&) noexcept = default;

Batch Injector::on_frame(const hal::CanFrame& frame, Side from, std::uint64_t now_us) {
  return impl_->on_frame(frame, from, now_us);
}

Batch Injector::poll(std::uint64_t now_us) {
  return impl_->poll(now_us);
}

std::uint64_t Injector::next_due_us() const {
  return impl_->next_due();
}

void Injector::finish(std::uint64_t now_us) {
  impl_->finish(now_us);
}

std::vector<LogEntry> Injector::take_log() {
  std::vector<LogEntry> out;
  out.swap(impl_->log);
  return out;
}

const Counters& Injector::counters() const {
  return impl_->counters;
}

std::size_t Injector::waiting() const {
  std::size_t n = impl_->queue.size();
  for (const Holder& h : impl_->holders) {
    n += h.frames.size();
  }
  return n;
}

}  // namespace inject
