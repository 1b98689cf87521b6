/**
 * @file fault_spec.cpp
 * @brief Parsing of the fault words and of --random-kinds, exact to the
 * microsecond (decimal seconds are read as text, never through a double).
 */
#include "tests/inject/fault_spec.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include "can_protocol/icd.hpp"
#include "hal/can_port.hpp"

namespace inject {
namespace {

constexpr std::uint64_t kUsPerS = 1000000U;
constexpr std::uint32_t kMaxStandardId = 0x7FFU;
constexpr std::size_t kMaxSecondsDigits = 9U;  // up to 999999999 s: no overflow in us

/// Whether a kind takes +DURATION.
enum class Duration : std::uint8_t { kOptional, kNone, kRequired };

struct KindInfo {
  FaultKind kind;
  const char* name;
  const char* usage;
  std::size_t min_params;
  std::size_t max_params;
  Duration duration;
};

constexpr std::array<KindInfo, 17> kKinds{{
    {FaultKind::kDrop, "drop", "drop:COB@T[+D]", 1U, 1U, Duration::kOptional},
    {FaultKind::kDelay, "delay", "delay:COB:MS@T[+D]", 2U, 2U, Duration::kOptional},
    {FaultKind::kDuplicate, "duplicate", "duplicate:COB@T[+D]", 1U, 1U, Duration::kOptional},
    {FaultKind::kReplay, "replay", "replay:COB:N@T[+D]", 2U, 2U, Duration::kOptional},
    {FaultKind::kReorder, "reorder", "reorder:COB@T", 1U, 1U, Duration::kNone},
    {FaultKind::kFlip, "flip", "flip:COB:BYTE:BIT@T[+D]", 3U, 3U, Duration::kOptional},
    {FaultKind::kForgeStale, "forge-stale", "forge-stale:COB@T", 1U, 1U, Duration::kNone},
    {FaultKind::kReaddress, "readdress", "readdress:COB:NEWCOB@T[+D]", 2U, 2U, Duration::kOptional},
    {FaultKind::kInsert, "insert", "insert:COB:HEXDATA@T", 2U, 2U, Duration::kNone},
    {FaultKind::kSilence, "silence", "silence:COB[,COB...]@T[+D]", 1U, 1U, Duration::kOptional},
    {FaultKind::kSilenceAll, "silence-all", "silence-all@T[+D]", 0U, 0U, Duration::kOptional},
    {FaultKind::kFlood, "flood", "flood:COB:RATE_HZ@T+D", 2U, 2U, Duration::kRequired},
    {FaultKind::kErrorFrame, "error-frame", "error-frame:CLASS@T[+D]", 1U, 1U, Duration::kOptional},
    {FaultKind::kEncFreeze, "enc-freeze", "enc-freeze:J@T[+D]", 1U, 1U, Duration::kOptional},
    {FaultKind::kEncJump, "enc-jump", "enc-jump:J:URAD@T[+D]", 2U, 2U, Duration::kOptional},
    {FaultKind::kEncVelocity, "enc-velocity", "enc-velocity:J:MRAD_S@T[+D]", 2U, 2U,
     Duration::kOptional},
    {FaultKind::kEncRange, "enc-range", "enc-range:J[:URAD]@T[+D]", 1U, 2U, Duration::kOptional},
}};

const KindInfo* find_kind(std::string_view name) {
  for (const KindInfo& k : kKinds) {
    if (name == k.name) {
      return &k;
    }
  }
  return nullptr;
}

const KindInfo& info_of(FaultKind kind) {
  for (const KindInfo& k : kKinds) {
    if (k.kind == kind) {
      return k;
    }
  }
  return kKinds[0];
}

std::string known_kinds() {
  std::string s;
  for (const KindInfo& k : kKinds) {
    if (!s.empty()) {
      s += ", ";
    }
    s += k.name;
  }
  return s;
}

bool is_digit(char c) {
  return c >= '0' && c <= '9';
}

int hex_value(char c) {
  if (c >= '0' && c <= '9') {
    return c - '0';
  }
  if (c >= 'a' && c <= 'f') {
    return c - 'a' + 10;
  }
  if (c >= 'A' && c <= 'F') {
    return c - 'A' + 10;
  }
  return -1;
}

std::vector<std::string_view> split(std::string_view s, char sep) {
  std::vector<std::string_view> parts;
  std::size_t from = 0U;
  for (;;) {
    const std::size_t at = s.find(sep, from);
    if (at == std::string_view::npos) {
      parts.push_back(s.substr(from));
      return parts;
    }
    parts.push_back(s.substr(from, at - from));
    from = at + 1U;
  }
}

/// Unsigned decimal digits only, at most @p max.
bool parse_unsigned(std::string_view s, std::uint64_t max, std::uint64_t& out) {
  if (s.empty() || s.size() > 19U) {
    return false;
  }
  std::uint64_t v = 0U;
  for (const char c : s) {
    if (!is_digit(c)) {
      return false;
    }
    v = v * 10U + static_cast<std::uint64_t>(c - '0');
  }
  if (v > max) {
    return false;
  }
  out = v;
  return true;
}

/// Optional sign, then decimal digits, within int32.
bool parse_int32(std::string_view s, std::int32_t& out) {
  bool negative = false;
  if (!s.empty() && (s.front() == '-' || s.front() == '+')) {
    negative = s.front() == '-';
    s.remove_prefix(1U);
  }
  std::uint64_t magnitude = 0U;
  const std::uint64_t limit = negative ? 2147483648U : 2147483647U;
  if (!parse_unsigned(s, limit, magnitude)) {
    return false;
  }
  const auto m = static_cast<std::int64_t>(magnitude);
  out = static_cast<std::int32_t>(negative ? -m : m);
  return true;
}

/**
 * @brief A decimal `DIGITS[.DIGITS]` scaled by 10^@p decimals into an integer,
 * exactly. @return false for anything else or for more than @p decimals
 * fraction digits (@p too_fine tells which).
 */
bool parse_fixed(std::string_view s, std::size_t decimals, std::uint64_t& out, bool& too_fine) {
  too_fine = false;
  const std::size_t dot = s.find('.');
  const std::string_view whole = s.substr(0U, dot);
  const std::string_view frac =
      dot == std::string_view::npos ? std::string_view{} : s.substr(dot + 1U);
  if (whole.empty() || whole.size() > kMaxSecondsDigits ||
      (dot != std::string_view::npos && frac.empty())) {
    return false;
  }
  std::uint64_t v = 0U;
  if (!parse_unsigned(whole, std::numeric_limits<std::uint64_t>::max(), v)) {
    return false;
  }
  for (const char c : frac) {
    if (!is_digit(c)) {
      return false;
    }
  }
  if (frac.size() > decimals) {
    too_fine = true;
    return false;
  }
  for (std::size_t i = 0U; i < decimals; ++i) {
    v = v * 10U + (i < frac.size() ? static_cast<std::uint64_t>(frac[i] - '0') : 0U);
  }
  out = v;
  return true;
}

bool parse_cob(std::string_view s, std::uint16_t& out) {
  if (s.size() < 3U || s.size() > 5U || s[0] != '0' || (s[1] != 'x' && s[1] != 'X')) {
    return false;
  }
  std::uint32_t v = 0U;
  for (const char c : s.substr(2U)) {
    const int h = hex_value(c);
    if (h < 0) {
      return false;
    }
    v = v * 16U + static_cast<std::uint32_t>(h);
  }
  if (v > kMaxStandardId) {
    return false;
  }
  out = static_cast<std::uint16_t>(v);
  return true;
}

/// Builds the message "fault 'WORD': WHAT" and returns false.
class Refusal {
 public:
  Refusal(std::string_view word, std::string& error) : word_(word), error_(error) {}
  bool operator()(const std::string& what) const {
    error_ = "fault '" + std::string(word_) + "': " + what;
    return false;
  }

 private:
  std::string_view word_;
  std::string& error_;
};

std::string quoted(std::string_view s) {
  return "'" + std::string(s) + "'";
}

const char* const kCobHint = "is not a standard COB-ID 0x000..0x7FF in hex (e.g. 0x103)";

bool parse_cob_param(std::string_view s, const char* what, std::uint16_t& out,
                     const Refusal& refuse) {
  if (!parse_cob(s, out)) {
    return refuse(std::string(what) + " " + quoted(s) + " " + kCobHint);
  }
  return true;
}

bool parse_axis(std::string_view s, std::uint8_t& axis, const Refusal& refuse) {
  std::uint64_t j = 0U;
  if (!parse_unsigned(s, canp::kAxisCount, j) || j == 0U) {
    return refuse("axis J " + quoted(s) + " is not 1..6");
  }
  axis = static_cast<std::uint8_t>(j);
  return true;
}

bool is_srdo_normal(std::uint16_t id) {
  if (id == canp::kStoCobId || id == canp::kHandleCobId) {
    return true;
  }
  for (std::size_t j = 1U; j <= canp::kAxisCount; ++j) {
    if (id == canp::encoder_cob_id(j)) {
      return true;
    }
  }
  return false;
}

bool parse_error_class(std::string_view s, std::uint32_t& bits) {
  for (const ErrorClassName& c : error_class_names()) {
    if (s == c.name) {
      bits = c.bits;
      return true;
    }
  }
  std::uint16_t v = 0U;
  if (parse_cob(s, v) && v >= 1U && v <= 0x1FFU) {
    bits = v;
    return true;
  }
  return false;
}

std::string class_list() {
  std::string s;
  for (const ErrorClassName& c : error_class_names()) {
    if (!s.empty()) {
      s += ", ";
    }
    s += c.name;
  }
  return s;
}

/// The kind-specific parameters (after KIND:), into @p out.
bool parse_params(const KindInfo& info, const std::vector<std::string_view>& p, FaultSpec& out,
                  const Refusal& refuse) {
  switch (info.kind) {
    case FaultKind::kDrop:
    case FaultKind::kDuplicate:
    case FaultKind::kReorder: {
      std::uint16_t id = 0U;
      if (!parse_cob_param(p[0], "COB-ID", id, refuse)) {
        return false;
      }
      out.cob_ids = {id};
      return true;
    }
    case FaultKind::kDelay: {
      std::uint16_t id = 0U;
      if (!parse_cob_param(p[0], "COB-ID", id, refuse)) {
        return false;
      }
      out.cob_ids = {id};
      bool too_fine = false;
      if (!parse_fixed(p[1], 3U, out.delay_us, too_fine)) {
        return refuse("delay MS " + quoted(p[1]) +
                      (too_fine ? " has more than 3 decimals (the resolution is 1 us)"
                                : " is not a number of milliseconds (e.g. 5 or 2.5)"));
      }
      if (out.delay_us == 0U) {
        return refuse("delay MS must be more than 0");
      }
      return true;
    }
    case FaultKind::kReplay: {
      std::uint16_t id = 0U;
      if (!parse_cob_param(p[0], "COB-ID", id, refuse)) {
        return false;
      }
      out.cob_ids = {id};
      std::uint64_t n = 0U;
      if (!parse_unsigned(p[1], kMaxReplayDepth, n) || n == 0U) {
        return refuse("replay N " + quoted(p[1]) + " is not 1.." + std::to_string(kMaxReplayDepth) +
                      " (frames back)");
      }
      out.replay_depth = static_cast<std::uint32_t>(n);
      return true;
    }
    case FaultKind::kFlip: {
      std::uint16_t id = 0U;
      if (!parse_cob_param(p[0], "COB-ID", id, refuse)) {
        return false;
      }
      out.cob_ids = {id};
      std::uint64_t byte = 0U;
      std::uint64_t bit = 0U;
      if (!parse_unsigned(p[1], hal::kMaxPayload - 1U, byte)) {
        return refuse("BYTE " + quoted(p[1]) + " is not 0..63 (0-based data byte)");
      }
      if (!parse_unsigned(p[2], 7U, bit)) {
        return refuse("BIT " + quoted(p[2]) + " is not 0..7");
      }
      out.byte_index = static_cast<std::uint8_t>(byte);
      out.bit_index = static_cast<std::uint8_t>(bit);
      return true;
    }
    case FaultKind::kForgeStale: {
      std::uint16_t id = 0U;
      if (!parse_cob_param(p[0], "COB-ID", id, refuse)) {
        return false;
      }
      if (!is_srdo_normal(id)) {
        return refuse("COB-ID " + cob_text(id) +
                      " is not the normal COB-ID of an SRDO (0x101, 0x103, 0x105, 0x107, "
                      "0x109, 0x10B, 0x10D, 0x10F)");
      }
      out.cob_ids = {id};
      return true;
    }
    case FaultKind::kReaddress: {
      std::uint16_t id = 0U;
      if (!parse_cob_param(p[0], "COB-ID", id, refuse) ||
          !parse_cob_param(p[1], "NEWCOB", out.new_cob_id, refuse)) {
        return false;
      }
      if (out.new_cob_id == id) {
        return refuse("NEWCOB is the same as COB");
      }
      out.cob_ids = {id};
      return true;
    }
    case FaultKind::kInsert: {
      std::uint16_t id = 0U;
      if (!parse_cob_param(p[0], "COB-ID", id, refuse)) {
        return false;
      }
      out.cob_ids = {id};
      const std::string_view hex = p[1];
      if (hex.size() % 2U != 0U || hex.size() > 2U * hal::kClassicMaxPayload) {
        return refuse("HEXDATA " + quoted(hex) +
                      " is not 0..8 bytes as an even number of hex digits (e.g. 0011223344556677)");
      }
      out.frame = hal::CanFrame{};
      out.frame.id = id;
      out.frame.len = static_cast<std::uint8_t>(hex.size() / 2U);
      for (std::size_t i = 0U; i < out.frame.len; ++i) {
        const int hi = hex_value(hex[2U * i]);
        const int lo = hex_value(hex[2U * i + 1U]);
        if (hi < 0 || lo < 0) {
          return refuse("HEXDATA " + quoted(hex) + " has a character that is not a hex digit");
        }
        out.frame.data[i] = static_cast<std::uint8_t>(hi * 16 + lo);
      }
      return true;
    }
    case FaultKind::kSilence: {
      const std::vector<std::string_view> ids = split(p[0], ',');
      if (ids.size() > kMaxSilenced) {
        return refuse("more than " + std::to_string(kMaxSilenced) + " COB-IDs");
      }
      out.cob_ids.clear();
      for (const std::string_view s : ids) {
        std::uint16_t id = 0U;
        if (!parse_cob_param(s, "COB-ID", id, refuse)) {
          return false;
        }
        for (const std::uint16_t seen : out.cob_ids) {
          if (seen == id) {
            return refuse("COB-ID " + cob_text(id) + " is listed twice");
          }
        }
        out.cob_ids.push_back(id);
      }
      return true;
    }
    case FaultKind::kSilenceAll:
      out.cob_ids.clear();
      return true;
    case FaultKind::kFlood: {
      std::uint16_t id = 0U;
      if (!parse_cob_param(p[0], "COB-ID", id, refuse)) {
        return false;
      }
      out.cob_ids = {id};
      bool too_fine = false;
      std::uint64_t milli_hz = 0U;
      if (!parse_fixed(p[1], 3U, milli_hz, too_fine)) {
        return refuse("RATE_HZ " + quoted(p[1]) +
                      (too_fine ? " has more than 3 decimals"
                                : " is not a number of frames per second (e.g. 2000)"));
      }
      out.rate_hz = static_cast<double>(milli_hz) / 1000.0;
      if (milli_hz == 0U || out.rate_hz > kMaxFloodRateHz) {
        return refuse("RATE_HZ " + quoted(p[1]) + " is not in (0, 100000]");
      }
      const double period = std::round(static_cast<double>(kUsPerS) / out.rate_hz);
      out.period_us = period < 1.0 ? 1U : static_cast<std::uint64_t>(period);
      return true;
    }
    case FaultKind::kErrorFrame:
      out.cob_ids.clear();
      if (!parse_error_class(p[0], out.error_class)) {
        return refuse("error class " + quoted(p[0]) + " is not one of " + class_list() +
                      " nor class bits 0x001..0x1FF in hex");
      }
      return true;
    case FaultKind::kEncFreeze:
    case FaultKind::kEncJump:
    case FaultKind::kEncVelocity:
    case FaultKind::kEncRange: {
      if (!parse_axis(p[0], out.axis, refuse)) {
        return false;
      }
      const std::uint16_t normal = canp::encoder_cob_id(out.axis);
      out.cob_ids = {normal, canp::inverted_cob_id(normal)};
      out.position_urad = info.kind == FaultKind::kEncRange ? kOutOfRangeUrad : 0;
      std::int32_t& value =
          info.kind == FaultKind::kEncVelocity ? out.velocity_mrad_s : out.position_urad;
      if (p.size() > 1U && !parse_int32(p[1], value)) {
        const char* what = info.kind == FaultKind::kEncVelocity ? "MRAD_S" : "URAD";
        return refuse(std::string(what) + " " + quoted(p[1]) +
                      " is not a signed decimal integer within 32 bits");
      }
      return true;
    }
  }
  return refuse("unhandled kind");
}

}  // namespace

const char* fault_kind_name(FaultKind kind) {
  return info_of(kind).name;
}

std::string cob_text(std::uint32_t id) {
  std::array<char, 16> buf{};
  (void)std::snprintf(buf.data(), buf.size(), "0x%03X", static_cast<unsigned>(id));
  return std::string(buf.data());
}

const std::vector<ErrorClassName>& error_class_names() {
  // The CAN_ERR_* classes of <linux/can/error.h>, as hal/can_port.hpp has them.
  static const std::vector<ErrorClassName> names{
      {"txtimeout", hal::kErrTxTimeout}, {"lostarb", hal::kErrLostArbitration},
      {"ctrl", hal::kErrController},     {"prot", hal::kErrProtocol},
      {"trx", hal::kErrTransceiver},     {"ack", hal::kErrNoAck},
      {"busoff", hal::kErrBusOff},       {"buserror", hal::kErrBusError},
      {"restarted", hal::kErrRestarted},
  };
  return names;
}

std::string error_class_text(std::uint32_t bits) {
  for (const ErrorClassName& c : error_class_names()) {
    if (c.bits == bits) {
      return c.name;
    }
  }
  return cob_text(bits);
}

bool parse_fault(std::string_view text, FaultSpec& out, std::string& error) {
  const Refusal refuse(text, error);
  const std::size_t at = text.find('@');
  if (at == std::string_view::npos) {
    return refuse("no @START (seconds), e.g. drop:0x103@2 or drop:0x103@2+0.5");
  }
  if (text.find('@', at + 1U) != std::string_view::npos) {
    return refuse("more than one '@'");
  }
  const std::vector<std::string_view> head = split(text.substr(0U, at), ':');
  const KindInfo* info = find_kind(head[0]);
  if (info == nullptr) {
    return refuse("unknown kind " + quoted(head[0]) + " (known: " + known_kinds() + ")");
  }
  const std::vector<std::string_view> params(head.begin() + 1, head.end());
  if (params.size() < info->min_params || params.size() > info->max_params) {
    return refuse(std::to_string(params.size()) + " parameter(s) after '" + info->name +
                  "'; usage: " + info->usage);
  }
  for (const std::string_view p : params) {
    if (p.empty() && info->kind != FaultKind::kInsert) {
      return refuse(std::string("an empty parameter; usage: ") + info->usage);
    }
  }
  FaultSpec spec;
  spec.kind = info->kind;
  spec.text = std::string(text);

  const std::string_view when = text.substr(at + 1U);
  const std::size_t plus = when.find('+');
  const std::string_view start = when.substr(0U, plus);
  bool too_fine = false;
  if (!parse_fixed(start, 6U, spec.start_us, too_fine)) {
    return refuse("START " + quoted(start) +
                  (too_fine ? " has more than 6 decimals (the resolution is 1 us)"
                            : " is not a number of seconds >= 0 (e.g. 2 or 2.5)"));
  }
  if (plus != std::string_view::npos) {
    const std::string_view dur = when.substr(plus + 1U);
    std::uint64_t d = 0U;
    if (!parse_fixed(dur, 6U, d, too_fine)) {
      return refuse("DURATION " + quoted(dur) +
                    (too_fine ? " has more than 6 decimals (the resolution is 1 us)"
                              : " is not a number of seconds (e.g. 1 or 0.5)"));
    }
    if (d == 0U) {
      return refuse("DURATION must be more than 0 s");
    }
    if (info->duration == Duration::kNone) {
      return refuse(std::string(info->name) + " takes no +DURATION; usage: " + info->usage);
    }
    spec.duration_us = d;
  } else if (info->duration == Duration::kRequired) {
    return refuse(std::string(info->name) + " needs a +DURATION; usage: " + info->usage);
  }
  if (!parse_params(*info, params, spec, refuse)) {
    return false;
  }
  out = std::move(spec);
  return true;
}

bool parse_seconds(std::string_view text, std::uint64_t& us, std::string& why) {
  bool too_fine = false;
  if (!parse_fixed(text, 6U, us, too_fine)) {
    why = too_fine ? "has more than 6 decimals (the resolution is 1 us)"
                   : "is not a number of seconds >= 0 (e.g. 2 or 2.5)";
    return false;
  }
  return true;
}

const char* random_kind_name(RandomKindId id) {
  switch (id) {
    case RandomKindId::kDrop:
      return "drop";
    case RandomKindId::kDuplicate:
      return "duplicate";
    case RandomKindId::kFlip:
      return "flip";
    case RandomKindId::kDelay:
      return "delay";
    case RandomKindId::kReplay:
      return "replay";
    case RandomKindId::kReorder:
      return "reorder";
  }
  return "unknown";
}

std::string random_kind_text(const RandomKind& kind) {
  std::string s = random_kind_name(kind.id);
  if (kind.id == RandomKindId::kDelay && kind.param != 0U) {
    std::array<char, 32> ms{};
    (void)std::snprintf(ms.data(), ms.size(), ":%llu.%03llu",
                        static_cast<unsigned long long>(kind.param / 1000U),
                        static_cast<unsigned long long>(kind.param % 1000U));
    s += ms.data();
  } else if (kind.id == RandomKindId::kReplay) {
    s += ":" + std::to_string(kind.param);
  }
  return s;
}

std::vector<RandomKind> default_random_kinds() {
  return {{RandomKindId::kDrop, 0U},
          {RandomKindId::kDuplicate, 0U},
          {RandomKindId::kFlip, 0U},
          {RandomKindId::kDelay, 0U}};
}

bool parse_random_kinds(std::string_view text, std::vector<RandomKind>& out, std::string& error) {
  static constexpr std::array<RandomKindId, 6> kAll{RandomKindId::kDrop,   RandomKindId::kDuplicate,
                                                    RandomKindId::kFlip,   RandomKindId::kDelay,
                                                    RandomKindId::kReplay, RandomKindId::kReorder};
  const char* const known = "drop, duplicate, flip, delay[:MS], replay[:N], reorder";
  std::vector<RandomKind> kinds;
  for (const std::string_view item : split(text, ',')) {
    const std::size_t colon = item.find(':');
    const std::string_view name = item.substr(0U, colon);
    const RandomKindId* found = nullptr;
    for (const RandomKindId& id : kAll) {
      if (name == random_kind_name(id)) {
        found = &id;
      }
    }
    const std::string where = "--random-kinds '" + std::string(text) + "': ";
    if (found == nullptr) {
      error = where + "unknown kind '" + std::string(item) + "' (known: " + known + ")";
      return false;
    }
    RandomKind k{*found, 0U};
    if (k.id == RandomKindId::kReplay) {
      k.param = 1U;
    }
    if (colon != std::string_view::npos) {
      const std::string_view arg = item.substr(colon + 1U);
      bool too_fine = false;
      if (k.id == RandomKindId::kDelay) {
        if (!parse_fixed(arg, 3U, k.param, too_fine) || k.param == 0U) {
          error = where + "delay MS '" + std::string(arg) +
                  "' is not a number of milliseconds > 0 with at most 3 decimals";
          return false;
        }
      } else if (k.id == RandomKindId::kReplay) {
        if (!parse_unsigned(arg, kMaxReplayDepth, k.param) || k.param == 0U) {
          error = where + "replay N '" + std::string(arg) + "' is not 1.." +
                  std::to_string(kMaxReplayDepth);
          return false;
        }
      } else {
        error = where + "'" + std::string(name) + "' takes no parameter";
        return false;
      }
    }
    for (const RandomKind& seen : kinds) {
      if (seen.id == k.id) {
        error = where + "'" + std::string(name) + "' is listed twice";
        return false;
      }
    }
    kinds.push_back(k);
  }
  out = std::move(kinds);
  return true;
}

}  // namespace inject
