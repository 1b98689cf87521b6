/**
 * @file fuzz_srdo.cpp
 * @brief libFuzzer harness: the ICD frame decoder (can_protocol/icd.hpp) and
 * the SRDO pair receivers behind a router (srdo_receiver.hpp, srdo_router.hpp).
 *
 * The input is a script: a header (SRVT, SCT, whether an STO receiver is
 * added, start time) and then operations, each with a time step: a raw frame,
 * a well-formed encoder / handle / STO pair (so that the fuzzer reaches the
 * accepting paths without having to find CRCs), a corrupted encoder pair, a
 * poll, a reset. Every outcome is checked against the ICD rules with the
 * harness's own bookkeeping of what each receiver was fed:
 *  - an accepted pair is made of the last normal and inverted frames fed to
 *    that receiver, both classic with the right DLC, no more than SRVT apart,
 *    bitwise inverted, with a right CRC (checked by an independent CRC), the
 *    counter in sequence; it re-encodes to exactly the same two frames (as
 *    they came);
 *  - every rejection names a cause that is true of the frames;
 *  - when the receiver is known to hold no half, a well-formed pair with the
 *    next counter inside SRVT is accepted (the receiver does not lose pairs);
 *  - the diagnostic counters equal the events returned, the router counts
 *    foreign COB-IDs and error frames;
 *  - decode -> encode is the identity on every raw payload the ICD defines.
 */
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>

#include "can_protocol/crc8.hpp"
#include "can_protocol/icd.hpp"
#include "can_protocol/srdo_receiver.hpp"
#include "can_protocol/srdo_router.hpp"
#include "hal/can_frame.hpp"
#include "tests/fuzz/fuzz_support.hpp"

namespace {

using Kind = canp::PairEvent::Kind;
using canp::Rejection;

/// A classic data frame carries no flag at all (the ICD, can_protocol).
constexpr std::uint8_t kNotClassic = 0xFFU;
/// Keeps every run short (-timeout=2): a few thousand operations at most.
constexpr std::size_t kMaxOps = 4096U;
constexpr std::size_t kStoIndex = 7U;

std::uint64_t elapsed(std::uint64_t later, std::uint64_t earlier) {
  return later >= earlier ? later - earlier : 0U;
}

/// One half as last fed to a receiver: the frame, when, and in which "epoch"
/// (the epoch moves on whenever the receiver must forget a waiting half).
struct Fed {
  bool present{false};
  hal::CanFrame frame{};
  std::uint64_t time_us{0U};
  std::uint64_t epoch{0U};
  std::uint64_t latest_now_us{0U};  ///< latest time the receiver saw since this half
};

/// What the harness knows about one receiver, from the ICD and the events alone.
struct Model {
  std::array<Fed, 2> half{};  ///< [0] normal, [1] inverted
  std::uint64_t epoch{0U};
  bool maybe_pending{false};  ///< false: the receiver certainly holds no half
  bool has_counter{false};
  std::uint8_t last_counter{0U};
  std::uint32_t accepted{0U};
  std::array<std::uint32_t, canp::kRejectionCount> rejected{};
  std::uint32_t halves_waited{0U};  ///< bound for the SRVT count
  std::uint32_t restarts{1U};       ///< configure + resets: bound for the SCT count
  std::uint32_t last_srvt{0U};
  std::uint32_t last_sct{0U};

  void forget_pending() {
    ++epoch;
    maybe_pending = false;
  }
  void reset() {
    forget_pending();
    has_counter = false;
    ++restarts;
  }
  void advance(std::uint64_t now_us) {
    for (Fed& h : half) {
      h.latest_now_us = std::max(h.latest_now_us, now_us);
    }
  }
};

struct Harness {
  canp::SrdoRouter router{};
  std::array<Model, canp::kMaxSrdos> model{};
  std::uint32_t unknown{0U};
  std::uint32_t errors{0U};
  std::uint32_t srvt_us{0U};
  std::uint64_t now_us{0U};
};

/// Index of the receiver that owns a standard ID, or kNoSrdo (own reckoning).
std::size_t owner_of(const Harness& h, const hal::CanFrame& f) {
  if ((f.flags & hal::kFlagExtended) != 0U) {
    return canp::kNoSrdo;
  }
  for (std::size_t i = 0U; i < h.router.size(); ++i) {
    const std::uint32_t cob = h.router.receiver(i).config().normal_cob_id;
    if (f.id == cob || f.id == cob + 1U) {
      return i;
    }
  }
  return canp::kNoSrdo;
}

bool inverted_pair(const hal::CanFrame& normal, const hal::CanFrame& inverted, std::uint8_t dlc) {
  for (std::uint8_t i = 0U; i < dlc; ++i) {
    if (inverted.data[i] != static_cast<std::uint8_t>(~normal.data[i])) {
      return false;
    }
  }
  return true;
}

/// An accepted pair re-encodes, from its decoded fields, to exactly the frames fed.
void check_reencodes(std::size_t index, const canp::PairEvent& e, const hal::CanFrame& normal,
                     const hal::CanFrame& inverted) {
  canp::FramePair again;
  if (index < canp::kAxisCount) {
    const canp::EncoderSample s = canp::decode_encoder(e.payload.data());
    FUZZ_CHECK(s.counter == e.counter);
    FUZZ_CHECK(canp::encode_encoder(index + 1U, s, again));
  } else if (index == canp::kHandleSrdoIndex) {
    const auto s = canp::decode_handle(e.payload.data());
    FUZZ_CHECK(s.has_value());
    FUZZ_CHECK(s.value().counter == e.counter);
    canp::encode_handle(s.value(), again);
  } else {
    const canp::StoSample s = canp::decode_sto(e.payload.data());
    FUZZ_CHECK(s.state <= canp::state_byte(canp::PlcState::kStartup));
    FUZZ_CHECK(s.counter == e.counter);
    canp::encode_sto(s, again);
  }
  FUZZ_CHECK(hal::same_frame(again.normal, normal));
  FUZZ_CHECK(hal::same_frame(again.inverted, inverted));
}

/// The ICD's content rules, written from the ICD's tables.
bool content_ok(std::size_t index, const std::uint8_t* p) {
  if (index == canp::kHandleSrdoIndex) {
    return p[0] <= 0x02U && (p[1] & 0xFCU) == 0U;
  }
  if (index == kStoIndex) {
    return p[1] <= 0x03U;
  }
  return true;
}

/// The receiver's counters agree with the events it returned.
void check_diagnostics(const Harness& h, std::size_t i) {
  const canp::SrdoDiagnostics& d = h.router.receiver(i).diagnostics();
  const Model& m = h.model[i];
  FUZZ_CHECK(d.accepted == m.accepted);
  for (std::size_t c = 0U; c < canp::kRejectionCount; ++c) {
    if (c == static_cast<std::size_t>(Rejection::kSrvtTimeout) ||
        c == static_cast<std::size_t>(Rejection::kSctTimeout)) {
      continue;  // counted while time passes, never returned by on_frame
    }
    FUZZ_CHECK(d.rejected[c] == m.rejected[c]);
  }
  FUZZ_CHECK(d.count(Rejection::kUnknownCobId) == 0U);
}

/// SRVT and SCT counts only grow, and within what the history allows.
void check_timeouts(Harness& h, std::size_t i) {
  const canp::SrdoDiagnostics& d = h.router.receiver(i).diagnostics();
  Model& m = h.model[i];
  const std::uint32_t srvt = d.count(Rejection::kSrvtTimeout);
  const std::uint32_t sct = d.count(Rejection::kSctTimeout);
  FUZZ_CHECK(srvt >= m.last_srvt && sct >= m.last_sct);
  FUZZ_CHECK(srvt <= m.halves_waited);         // each waiting half expires once at most
  FUZZ_CHECK(sct <= m.accepted + m.restarts);  // an outage ends only by a pair or a reset
  m.last_srvt = srvt;
  m.last_sct = sct;
}

/// Route one frame and check the outcome.
void feed(Harness& h, const hal::CanFrame& f) {
  const std::uint64_t t = h.now_us;
  const std::size_t owner = owner_of(h, f);
  const std::uint32_t srvt_before = h.router.rejections(Rejection::kSrvtTimeout);
  const canp::RoutedEvent r = h.router.on_frame(f, t);
  // half_expired says exactly whether this call expired a pending half.
  const std::uint32_t srvt_after = h.router.rejections(Rejection::kSrvtTimeout);
  FUZZ_CHECK(srvt_after - srvt_before <= 1U);
  FUZZ_CHECK(r.event.half_expired == (srvt_after != srvt_before));

  if ((f.flags & hal::kFlagError) != 0U) {
    ++h.errors;
    FUZZ_CHECK(r.index == canp::kNoSrdo && r.event.kind == Kind::kNone);
    FUZZ_CHECK(h.router.error_frames() == h.errors);
    return;
  }
  if (owner == canp::kNoSrdo) {
    ++h.unknown;
    FUZZ_CHECK(r.index == canp::kNoSrdo && r.event.kind == Kind::kRejected);
    FUZZ_CHECK(r.event.cause == Rejection::kUnknownCobId && r.event.time_us == t);
    FUZZ_CHECK(h.router.unknown_cob_ids() == h.unknown);
    return;
  }
  FUZZ_CHECK(r.index == owner);
  Model& m = h.model[owner];
  const canp::SrdoReceiver& rx = h.router.receiver(owner);
  const canp::SrdoConfig& cfg = rx.config();
  const std::size_t this_half = f.id == cfg.normal_cob_id ? 0U : 1U;
  const Fed other = m.half[1U - this_half];
  m.advance(t);
  m.half[this_half] = Fed{true, f, t, m.epoch, t};
  const canp::PairEvent& e = r.event;
  const bool classic = (f.flags & kNotClassic) == 0U;

  if (e.kind == Kind::kNone) {
    FUZZ_CHECK(classic && f.len == cfg.dlc);
    m.maybe_pending = true;
    ++m.halves_waited;
  } else if (e.kind == Kind::kRejected) {
    FUZZ_CHECK(e.time_us == t);
    ++m.rejected[static_cast<std::size_t>(e.cause)];
    switch (e.cause) {
      case Rejection::kWrongFormat:
        FUZZ_CHECK(!classic);
        m.forget_pending();
        break;
      case Rejection::kWrongDlc:
        FUZZ_CHECK(classic && f.len != cfg.dlc);
        m.forget_pending();
        break;
      case Rejection::kDuplicateHalf:
        FUZZ_CHECK(classic && f.len == cfg.dlc);
        m.maybe_pending = true;
        ++m.halves_waited;
        break;
      case Rejection::kNotInverted:
      case Rejection::kCrc:
      case Rejection::kCounterRepeated:
      case Rejection::kCounterSkipped:
      case Rejection::kInvalidContent: {
        // A completed pair: its other half is the one fed last, in this epoch.
        FUZZ_CHECK(classic && f.len == cfg.dlc);
        FUZZ_CHECK(other.present && other.epoch == m.epoch);
        const hal::CanFrame& normal = this_half == 0U ? f : other.frame;
        const hal::CanFrame& inverted = this_half == 0U ? other.frame : f;
        const std::uint8_t n = cfg.dlc;
        const bool inv = inverted_pair(normal, inverted, n);
        const bool crc = fuzz::reference_crc(static_cast<std::uint16_t>(cfg.normal_cob_id),
                                             normal.data.data(), n - 1U) == normal.data[n - 1U];
        const std::uint8_t counter = normal.data[n - 2U];
        if (e.cause == Rejection::kNotInverted) {
          FUZZ_CHECK(!inv);
        } else if (e.cause == Rejection::kCrc) {
          FUZZ_CHECK(inv && !crc);
        } else if (e.cause == Rejection::kCounterRepeated) {
          FUZZ_CHECK(inv && crc && m.has_counter && counter == m.last_counter);
        } else if (e.cause == Rejection::kCounterSkipped) {
          FUZZ_CHECK(inv && crc && m.has_counter && counter != m.last_counter &&
                     counter != static_cast<std::uint8_t>(m.last_counter + 1U));
        } else {
          // A genuine frame with undefined content still moves the sequence on.
          FUZZ_CHECK(inv && crc && !content_ok(owner, normal.data.data()));
          FUZZ_CHECK(!m.has_counter || counter == static_cast<std::uint8_t>(m.last_counter + 1U));
          m.has_counter = true;
          m.last_counter = counter;
        }
        m.forget_pending();
        break;
      }
      case Rejection::kSrvtTimeout:
      case Rejection::kSctTimeout:
      case Rejection::kUnknownCobId:
      default:
        FUZZ_CHECK(false);  // on_frame only counts these, it never returns them
        break;
    }
  } else {
    FUZZ_CHECK(e.kind == Kind::kAccepted);
    FUZZ_CHECK(classic && f.len == cfg.dlc && e.time_us == t);
    FUZZ_CHECK(other.present && other.epoch == m.epoch);
    FUZZ_CHECK((other.frame.flags & kNotClassic) == 0U && other.frame.len == cfg.dlc);
    // ICD rule 2: the halves no more than SRVT apart, at no time in between.
    FUZZ_CHECK(elapsed(other.latest_now_us, other.time_us) <= cfg.srvt_us);
    FUZZ_CHECK(elapsed(t, other.time_us) <= cfg.srvt_us);
    const hal::CanFrame& normal = this_half == 0U ? f : other.frame;
    const hal::CanFrame& inverted = this_half == 0U ? other.frame : f;
    const std::uint8_t n = cfg.dlc;
    FUZZ_CHECK(inverted_pair(normal, inverted, n));
    FUZZ_CHECK(fuzz::reference_crc(static_cast<std::uint16_t>(cfg.normal_cob_id),
                                   normal.data.data(), n - 1U) == normal.data[n - 1U]);
    FUZZ_CHECK(e.counter == normal.data[n - 2U]);
    FUZZ_CHECK(!m.has_counter || e.counter == static_cast<std::uint8_t>(m.last_counter + 1U));
    FUZZ_CHECK(content_ok(owner, normal.data.data()));
    for (std::uint8_t i = 0U; i < n; ++i) {
      FUZZ_CHECK(e.payload[i] == normal.data[i]);
    }
    check_reencodes(owner, e, normal, inverted);
    m.has_counter = true;
    m.last_counter = e.counter;
    ++m.accepted;
    m.forget_pending();
    FUZZ_CHECK(rx.has_accepted() && rx.last_accept_us() == t && !rx.timed_out(t));
  }
  check_diagnostics(h, owner);
  check_timeouts(h, owner);
}

/// Decode -> encode is the identity on the bytes the ICD defines, for any payload.
void check_decoders(const hal::CanFrame& f) {
  const std::uint8_t* p = f.data.data();
  canp::FramePair again;
  const canp::EncoderSample enc = canp::decode_encoder(p);
  FUZZ_CHECK(canp::encode_encoder(1U, enc, again));
  FUZZ_CHECK(std::equal(p, p + 7, again.normal.data.data()));
  FUZZ_CHECK(again.normal.data[7] == fuzz::reference_crc(0x103U, p, 7U));

  const auto handle = canp::decode_handle(p);
  const bool handle_ok = handle.has_value();
  FUZZ_CHECK(handle_ok == content_ok(canp::kHandleSrdoIndex, p));
  FUZZ_CHECK(handle_ok == canp::content_valid(canp::kHandleCobId, p));
  if (handle_ok) {
    canp::encode_handle(handle.value(), again);
    FUZZ_CHECK(std::equal(p, p + 3, again.normal.data.data()));
  }
  const canp::StoSample sto = canp::decode_sto(p);
  canp::encode_sto(sto, again);
  FUZZ_CHECK(std::equal(p, p + 3, again.normal.data.data()));
  FUZZ_CHECK(canp::content_valid(canp::kStoCobId, p) == content_ok(kStoIndex, p));
  FUZZ_CHECK(canp::content_valid(canp::encoder_cob_id(3U), p));

  const hal::CanFrame inv = canp::invert(f);
  FUZZ_CHECK(inv.id == f.id + 1U && inv.len == f.len && inv.flags == f.flags);
  for (std::uint8_t i = 0U; i < f.len; ++i) {
    FUZZ_CHECK(inv.data[i] == static_cast<std::uint8_t>(~f.data[i]));
  }
  const std::size_t n = std::min<std::size_t>(f.len, hal::kMaxPayload);
  const auto cob = static_cast<std::uint16_t>(f.id & 0xFFFFU);
  FUZZ_CHECK(canp::icd_crc(cob, p, n) == fuzz::reference_crc(cob, p, n));
}

/// A counter for a generated pair: mostly the one the receiver expects next.
std::uint8_t pick_counter(fuzz::Input& in, const Model& m) {
  const std::uint8_t c = in.u8();
  return c < 0x80U ? static_cast<std::uint8_t>(m.last_counter + 1U) : c;
}

/**
 * True when the harness can tell for certain that receiver @p index must
 * accept pair @p p fed with @p gap between its halves: it holds no half, the
 * pair is intact, inside SRVT, with valid content and the next counter.
 */
bool expect_accept(const Harness& h, std::size_t index, const canp::FramePair& p,
                   std::uint64_t gap) {
  if (index >= h.router.size()) {
    return false;
  }
  const Model& m = h.model[index];
  const canp::SrdoConfig& cfg = h.router.receiver(index).config();
  const std::uint8_t counter = p.normal.data[cfg.dlc - 2U];
  const bool intact =
      p.normal.id == cfg.normal_cob_id && p.normal.len == cfg.dlc && p.inverted.len == cfg.dlc &&
      inverted_pair(p.normal, p.inverted, cfg.dlc) &&
      fuzz::reference_crc(static_cast<std::uint16_t>(cfg.normal_cob_id), p.normal.data.data(),
                          cfg.dlc - 1U) == p.normal.data[cfg.dlc - 1U];
  return !m.maybe_pending && gap <= cfg.srvt_us && intact &&
         content_ok(index, p.normal.data.data()) &&
         (!m.has_counter || counter == static_cast<std::uint8_t>(m.last_counter + 1U));
}

/// Feed a pair in the order and with the gap the input chooses (the gap up to
/// twice SRVT, so that both sides of the limit are tried).
void feed_pair(Harness& h, fuzz::Input& in, std::size_t index, const canp::FramePair& p) {
  const std::uint8_t order = in.u8();
  const std::uint64_t gap = in.u16() % (2U * static_cast<std::uint64_t>(h.srvt_us) + 2U);
  const bool certain = expect_accept(h, index, p, gap);
  const std::uint32_t before = index < h.router.size() ? h.model[index].accepted : 0U;
  feed(h, (order & 1U) != 0U ? p.inverted : p.normal);
  h.now_us += gap;
  feed(h, (order & 1U) != 0U ? p.normal : p.inverted);
  if (certain) {
    FUZZ_CHECK(h.model[index].accepted == before + 1U);
  }
}

/// A pair sealed with the harness's CRC, whatever its content.
canp::FramePair sealed(std::uint16_t cob, std::uint8_t dlc, const std::uint8_t* head) {
  canp::FramePair p;
  p.normal.id = cob;
  p.normal.len = dlc;
  std::copy(head, head + dlc - 1U, p.normal.data.begin());
  p.normal.data[dlc - 1U] = fuzz::reference_crc(cob, head, dlc - 1U);
  p.inverted = canp::invert(p.normal);
  return p;
}

void run(fuzz::Input& in) {
  Harness h;
  const std::uint32_t srvt = in.u16();
  const std::uint32_t sct = static_cast<std::uint32_t>(in.u16()) * 8U;
  const std::uint8_t setup = in.u8();
  h.now_us = in.u32();
  h.srvt_us = srvt;
  // A zero SRVT or SCT is refused: then no receiver exists and all is foreign.
  FUZZ_CHECK(canp::add_plc_inputs(h.router, srvt, sct, h.now_us) == (srvt > 0U && sct > 0U));
  FUZZ_CHECK(h.router.size() == ((srvt > 0U && sct > 0U) ? 7U : 0U));
  if ((setup & 1U) != 0U && h.router.size() == 7U) {
    FUZZ_CHECK(h.router.add(canp::SrdoConfig{canp::kStoCobId, canp::kStoDlc, srvt, sct}, h.now_us));
  }
  // The same COB-IDs twice are refused.
  if (h.router.size() > 0U) {
    FUZZ_CHECK(!h.router.add(
        canp::SrdoConfig{canp::encoder_cob_id(2U), canp::kEncoderDlc, srvt + 1U, sct + 1U},
        h.now_us));
  }

  for (std::size_t op_count = 0U; op_count < kMaxOps && !in.empty(); ++op_count) {
    const std::uint8_t op = in.u8();
    const std::uint16_t step = in.u16();
    // Time mostly runs forward; now and then it jumps back (the receiver must
    // treat that as no time elapsed, never as a huge elapsed time).
    h.now_us = (op & 0xF0U) == 0xF0U ? h.now_us - std::min<std::uint64_t>(h.now_us, step)
                                     : h.now_us + step;
    switch (op % 8U) {
      case 0U: {  // a raw frame, mostly on the PLC's COB-IDs
        hal::CanFrame f;
        const std::uint8_t sel = in.u8();
        const std::uint16_t raw_id = in.u16();
        f.id = sel < 0xC0U ? 0x101U + (sel % 16U) : raw_id & 0x7FFU;
        const std::uint8_t fl = in.u8();
        f.flags = (fl & 0xC0U) == 0xC0U ? static_cast<std::uint8_t>(fl & 0x3FU) : 0U;
        if ((f.flags & hal::kFlagExtended) != 0U) {
          f.id = ((static_cast<std::uint32_t>(raw_id) << 13U) | sel) & 0x1FFFFFFFU;
        }
        const std::uint8_t lb = in.u8();
        f.len = static_cast<std::uint8_t>(lb < 0xC0U ? lb % 9U : lb % 65U);
        for (std::uint8_t i = 0U; i < f.len; ++i) {
          f.data[i] = in.u8();
        }
        check_decoders(f);
        feed(h, f);
        break;
      }
      case 1U:    // a well-formed encoder pair
      case 4U: {  // the same, then damaged
        const std::size_t axis = 1U + in.u8() % canp::kAxisCount;
        canp::EncoderSample s;
        s.position_urad = static_cast<std::int32_t>(in.u32());
        s.velocity_mrad_s = static_cast<std::int16_t>(in.u16());
        s.counter = pick_counter(in, h.model[axis - 1U]);
        canp::FramePair p;
        FUZZ_CHECK(canp::encode_encoder(axis, s, p));
        FUZZ_CHECK(p.normal.data[7] == fuzz::reference_crc(static_cast<std::uint16_t>(p.normal.id),
                                                           p.normal.data.data(), 7U));
        if (op % 8U == 4U) {
          const std::uint8_t where = in.u8();
          const std::uint8_t mask = in.u8();
          hal::CanFrame& target = (where & 8U) != 0U ? p.inverted : p.normal;
          target.data[where % 8U] ^= mask == 0U ? std::uint8_t{1U} : mask;
        }
        feed_pair(h, in, axis - 1U, p);
        break;
      }
      case 2U: {  // a handle pair, its content mostly valid
        std::array<std::uint8_t, 3> head{};
        const std::uint8_t enabling = in.u8();
        const std::uint8_t buttons = in.u8();
        head[0] = enabling < 0xF0U ? static_cast<std::uint8_t>(enabling % 3U) : enabling;
        head[1] = buttons < 0xF0U ? static_cast<std::uint8_t>(buttons & 0x03U) : buttons;
        head[2] = pick_counter(in, h.model[canp::kHandleSrdoIndex]);
        feed_pair(h, in, canp::kHandleSrdoIndex,
                  sealed(canp::kHandleCobId, canp::kHandleDlc, head.data()));
        break;
      }
      case 3U: {  // an STO pair (a receiver only when the header asked for one)
        std::array<std::uint8_t, 3> head{};
        head[0] = in.u8();
        const std::uint8_t state = in.u8();
        head[1] = state < 0xF0U ? static_cast<std::uint8_t>(state % 4U) : state;
        head[2] = pick_counter(in, h.model[kStoIndex]);
        feed_pair(h, in, kStoIndex, sealed(canp::kStoCobId, canp::kStoDlc, head.data()));
        break;
      }
      case 5U:
      case 6U: {  // time passes without a frame; poll() reports exactly the halves it expired
        const std::uint32_t before = h.router.rejections(Rejection::kSrvtTimeout);
        const std::uint32_t expired = h.router.poll(h.now_us);
        FUZZ_CHECK(expired == h.router.rejections(Rejection::kSrvtTimeout) - before);
        for (std::size_t i = 0U; i < h.router.size(); ++i) {
          h.model[i].advance(h.now_us);
          check_timeouts(h, i);
          const canp::SrdoReceiver& rx = h.router.receiver(i);
          FUZZ_CHECK(rx.timed_out(h.now_us) ==
                     (elapsed(h.now_us, rx.last_accept_us()) > rx.config().sct_us));
        }
        break;
      }
      case 7U:
      default: {  // a reset, of all receivers or of one (perhaps not existing)
        const std::uint8_t which = in.u8();
        if (which >= 0x80U) {
          h.router.reset_all(h.now_us);
          for (std::size_t i = 0U; i < h.router.size(); ++i) {
            h.model[i].reset();
          }
        } else {
          const std::size_t i = which % (canp::kMaxSrdos + 1U);
          h.router.reset_one(i, h.now_us);
          if (i < h.router.size()) {
            h.model[i].reset();
          }
        }
        for (std::size_t i = 0U; i < h.router.size(); ++i) {
          const canp::SrdoReceiver& rx = h.router.receiver(i);
          FUZZ_CHECK(h.model[i].has_counter == rx.has_accepted());
        }
        break;
      }
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Input in{data, size};
  run(in);
  return 0;
}
