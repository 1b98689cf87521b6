/**
 * @file fuzz_srdo.cpp
 * @brief libFuzzer harness: the ICD frame decoder (can_protocol/icd.hpp) and
 * the SRDO pair receivers behind a router (srdo_receiver.hpp, srdo_router.hpp).
 *
 * The input is a script: a header (SRVT, SCT, whether an STO receiver is
 * added, start time) and then operations, each with a time step: a raw frame,
 * a well-formed encoder / handle / STO pair (so that the fuzzer reaches the
 * accepting paths without having to find CRCs), a corrupted encoder pair, a
 * poll, a reset. Every outcome is checked against a model of the receiver
 * written here from the ICD's rules and can_protocol/ICD.md's corner cases
 * (the halves of several cycles in flight at once, duplicates, the waiting
 * capacity), fed the same frames at the same times:
 *  - each call's event is the model's: accepted, nothing, or rejected with
 *    the model's cause; the halves waiting and the next SRVT expiry agree;
 *  - an accepted pair is bitwise inverted with a right CRC (checked by an
 *    independent CRC), the counter in sequence, and it re-encodes to exactly
 *    the same two frames (as they came);
 *  - the diagnostic counters equal the events returned, each expired half
 *    counted once; the router counts foreign COB-IDs and error frames;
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

bool inverted_pair(const hal::CanFrame& normal, const hal::CanFrame& inverted, std::uint8_t dlc) {
  for (std::uint8_t i = 0U; i < dlc; ++i) {
    if (inverted.data[i] != static_cast<std::uint8_t>(~normal.data[i])) {
      return false;
    }
  }
  return true;
}

bool identical(const hal::CanFrame& a, const hal::CanFrame& b) {
  return a.id == b.id && a.len == b.len && a.flags == b.flags &&
         std::equal(a.data.begin(), a.data.begin() + a.len, b.data.begin());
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

/// Halves of one kind that wait, as can_protocol/ICD.md gives it (written
/// here, not taken from the receiver, so that a receiver holding fewer fails).
constexpr std::size_t kWaitingCapacity = 4U;

/// What the model says one frame does.
struct Outcome {
  Kind kind{Kind::kNone};
  Rejection cause{Rejection::kWrongDlc};
  hal::CanFrame normal{};  ///< the pair judged, when a pair was judged
  hal::CanFrame inverted{};
  std::uint64_t partner_us{0U};  ///< when the half that waited was received
};

/// One receiver as the ICD and can_protocol/ICD.md describe it.
struct Model {
  struct Half {
    hal::CanFrame frame{};
    std::uint64_t time_us{0U};
  };
  std::array<Half, kWaitingCapacity> waiting{};  ///< oldest first, all of one kind
  std::size_t waiting_count{0U};
  bool has_counter{false};
  std::uint8_t last_counter{0U};
  std::uint32_t accepted{0U};
  std::array<std::uint32_t, canp::kRejectionCount> rejected{};
  std::uint32_t restarts{1U};  ///< configure + resets: bound for the SCT count
  std::uint32_t last_sct{0U};

  void remove(std::size_t at) {
    std::copy(waiting.begin() + static_cast<std::ptrdiff_t>(at) + 1,
              waiting.begin() + static_cast<std::ptrdiff_t>(waiting_count),
              waiting.begin() + static_cast<std::ptrdiff_t>(at));
    --waiting_count;
  }
  void append(const hal::CanFrame& f, std::uint64_t t) {
    waiting[waiting_count] = Half{f, t};
    ++waiting_count;
  }
  void reset() {
    waiting_count = 0U;
    has_counter = false;
    ++restarts;
  }
  /// Time passes to @p now_us: the halves older than SRVT go; how many.
  std::uint32_t expire(std::uint64_t now_us, std::uint32_t srvt_us) {
    std::uint32_t gone = 0U;
    std::size_t i = 0U;
    while (i < waiting_count) {
      if (elapsed(now_us, waiting[i].time_us) > srvt_us) {
        remove(i);
        ++gone;
      } else {
        ++i;
      }
    }
    rejected[static_cast<std::size_t>(Rejection::kSrvtTimeout)] += gone;
    return gone;
  }
  std::uint64_t next_expiry_us(std::uint32_t srvt_us) const {
    std::uint64_t at = UINT64_MAX;
    for (std::size_t i = 0U; i < waiting_count; ++i) {
      const std::uint64_t t = waiting[i].time_us;
      at = std::min(at, t > UINT64_MAX - srvt_us - 1U ? UINT64_MAX : t + srvt_us + 1U);
    }
    return at;
  }
  /// ICD rules 4 and 5 and the content, on a pair whose halves invert each other.
  Outcome judge(std::size_t index, const canp::SrdoConfig& cfg, const hal::CanFrame& normal,
                const hal::CanFrame& inverted) {
    Outcome o{Kind::kRejected, Rejection::kCrc, normal, inverted};
    const std::uint8_t n = cfg.dlc;
    if (fuzz::reference_crc(static_cast<std::uint16_t>(cfg.normal_cob_id), normal.data.data(),
                            n - 1U) != normal.data[n - 1U]) {
      return o;
    }
    const std::uint8_t counter = normal.data[n - 2U];
    if (has_counter && counter == last_counter) {
      o.cause = Rejection::kCounterRepeated;
      return o;
    }
    if (has_counter && counter != static_cast<std::uint8_t>(last_counter + 1U)) {
      o.cause = Rejection::kCounterSkipped;
      return o;
    }
    has_counter = true;
    last_counter = counter;
    if (!content_ok(index, normal.data.data())) {
      o.cause = Rejection::kInvalidContent;
      return o;
    }
    o.kind = Kind::kAccepted;
    return o;
  }
  /// One frame of this object, after time passed to @p t.
  Outcome take(std::size_t index, const canp::SrdoConfig& cfg, const hal::CanFrame& f,
               std::uint64_t t) {
    if ((f.flags & kNotClassic) != 0U || f.len != cfg.dlc) {
      waiting_count = 0U;
      return Outcome{Kind::kRejected,
                     (f.flags & kNotClassic) != 0U ? Rejection::kWrongFormat : Rejection::kWrongDlc,
                     {},
                     {}};
    }
    const bool normal = f.id == cfg.normal_cob_id;
    if (waiting_count > 0U && (waiting[0].frame.id == cfg.normal_cob_id) != normal) {
      for (std::size_t i = 0U; i < waiting_count; ++i) {
        const hal::CanFrame other = waiting[i].frame;
        if (normal ? inverted_pair(f, other, cfg.dlc) : inverted_pair(other, f, cfg.dlc)) {
          const std::uint64_t partner_us = waiting[i].time_us;
          remove(i);
          Outcome o = normal ? judge(index, cfg, f, other) : judge(index, cfg, other, f);
          o.partner_us = partner_us;
          return o;
        }
      }
      remove(0U);
      return Outcome{Kind::kRejected, Rejection::kNotInverted, {}, {}};
    }
    Outcome o{};
    for (std::size_t i = 0U; i < waiting_count; ++i) {
      if (identical(waiting[i].frame, f)) {
        remove(i);
        o = Outcome{Kind::kRejected, Rejection::kDuplicateHalf, {}, {}};
        break;
      }
    }
    if (o.kind == Kind::kNone && waiting_count == kWaitingCapacity) {
      remove(0U);
      o = Outcome{Kind::kRejected, Rejection::kWaitingOverflow, {}, {}};
    }
    append(f, t);
    return o;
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

/// The receiver's counters agree with the events it returned.
void check_diagnostics(const Harness& h, std::size_t i) {
  const canp::SrdoDiagnostics& d = h.router.receiver(i).diagnostics();
  const Model& m = h.model[i];
  FUZZ_CHECK(d.accepted == m.accepted);
  for (std::size_t c = 0U; c < canp::kRejectionCount; ++c) {
    if (c == static_cast<std::size_t>(Rejection::kSctTimeout)) {
      continue;  // counted while time passes, never returned by on_frame
    }
    FUZZ_CHECK(d.rejected[c] == m.rejected[c]);
  }
  FUZZ_CHECK(d.count(Rejection::kUnknownCobId) == 0U);
}

/// The SCT count only grows, and within what the history allows; the
/// waiting halves are the model's.
void check_timeouts(Harness& h, std::size_t i) {
  const canp::SrdoReceiver& rx = h.router.receiver(i);
  Model& m = h.model[i];
  const std::uint32_t sct = rx.diagnostics().count(Rejection::kSctTimeout);
  FUZZ_CHECK(sct >= m.last_sct);
  FUZZ_CHECK(sct <= m.accepted + m.restarts);  // an outage ends only by a pair or a reset
  m.last_sct = sct;
  FUZZ_CHECK(rx.waiting_halves() == m.waiting_count);
  FUZZ_CHECK(rx.next_srvt_expiry_us() == m.next_expiry_us(rx.config().srvt_us));
}

/// Route one frame and check the outcome against the model.
void feed(Harness& h, const hal::CanFrame& f) {
  const std::uint64_t t = h.now_us;
  const std::size_t owner = owner_of(h, f);
  const std::uint32_t srvt_before = h.router.rejections(Rejection::kSrvtTimeout);
  const canp::RoutedEvent r = h.router.on_frame(f, t);
  const std::uint32_t srvt_after = h.router.rejections(Rejection::kSrvtTimeout);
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
  // ICD rule 2: a half waits no longer than SRVT; each that did is counted once.
  FUZZ_CHECK(srvt_after - srvt_before == m.expire(t, cfg.srvt_us));
  const Outcome want = m.take(owner, cfg, f, t);
  const canp::PairEvent& e = r.event;
  FUZZ_CHECK(e.kind == want.kind);
  if (e.kind == Kind::kRejected) {
    FUZZ_CHECK(e.cause == want.cause && e.time_us == t);
    ++m.rejected[static_cast<std::size_t>(e.cause)];
  } else if (e.kind == Kind::kAccepted) {
    // Whatever the model: an accepted pair meets the ICD's rules 1-4 (rule 5
    // by the counter check below), its halves no more than SRVT apart.
    const hal::CanFrame& normal = want.normal;
    const std::uint8_t n = cfg.dlc;
    FUZZ_CHECK(normal.len == n && want.inverted.len == n && normal.id == cfg.normal_cob_id);
    FUZZ_CHECK((normal.flags | want.inverted.flags) == 0U);
    FUZZ_CHECK(inverted_pair(normal, want.inverted, n));
    FUZZ_CHECK(fuzz::reference_crc(static_cast<std::uint16_t>(cfg.normal_cob_id),
                                   normal.data.data(), n - 1U) == normal.data[n - 1U]);
    FUZZ_CHECK(elapsed(t, want.partner_us) <= cfg.srvt_us);
    FUZZ_CHECK(e.time_us == t && e.counter == normal.data[n - 2U]);
    for (std::uint8_t i = 0U; i < n; ++i) {
      FUZZ_CHECK(e.payload[i] == normal.data[i]);
    }
    check_reencodes(owner, e, normal, want.inverted);
    ++m.accepted;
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

/// Feed a pair in the order and with the gap the input chooses (the gap up to
/// twice SRVT, so that both sides of the limit are tried).
void feed_pair(Harness& h, fuzz::Input& in, const canp::FramePair& p) {
  const std::uint8_t order = in.u8();
  const std::uint64_t gap = in.u16() % (2U * static_cast<std::uint64_t>(h.srvt_us) + 2U);
  feed(h, (order & 1U) != 0U ? p.inverted : p.normal);
  h.now_us += gap;
  feed(h, (order & 1U) != 0U ? p.normal : p.inverted);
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
        feed_pair(h, in, p);
        break;
      }
      case 2U: {  // a handle pair, its content mostly valid
        std::array<std::uint8_t, 3> head{};
        const std::uint8_t enabling = in.u8();
        const std::uint8_t buttons = in.u8();
        head[0] = enabling < 0xF0U ? static_cast<std::uint8_t>(enabling % 3U) : enabling;
        head[1] = buttons < 0xF0U ? static_cast<std::uint8_t>(buttons & 0x03U) : buttons;
        head[2] = pick_counter(in, h.model[canp::kHandleSrdoIndex]);
        feed_pair(h, in, sealed(canp::kHandleCobId, canp::kHandleDlc, head.data()));
        break;
      }
      case 3U: {  // an STO pair (a receiver only when the header asked for one)
        std::array<std::uint8_t, 3> head{};
        head[0] = in.u8();
        const std::uint8_t state = in.u8();
        head[1] = state < 0xF0U ? static_cast<std::uint8_t>(state % 4U) : state;
        head[2] = pick_counter(in, h.model[kStoIndex]);
        feed_pair(h, in, sealed(canp::kStoCobId, canp::kStoDlc, head.data()));
        break;
      }
      case 5U:
      case 6U: {  // time passes without a frame; poll() reports exactly the halves it expired
        const std::uint32_t before = h.router.rejections(Rejection::kSrvtTimeout);
        const std::uint32_t expired = h.router.poll(h.now_us);
        FUZZ_CHECK(expired == h.router.rejections(Rejection::kSrvtTimeout) - before);
        std::uint32_t modelled = 0U;
        for (std::size_t i = 0U; i < h.router.size(); ++i) {
          modelled += h.model[i].expire(h.now_us, h.router.receiver(i).config().srvt_us);
          check_diagnostics(h, i);
          check_timeouts(h, i);
          const canp::SrdoReceiver& rx = h.router.receiver(i);
          FUZZ_CHECK(rx.timed_out(h.now_us) ==
                     (elapsed(h.now_us, rx.last_accept_us()) > rx.config().sct_us));
        }
        FUZZ_CHECK(expired == modelled);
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
