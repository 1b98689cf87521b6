/**
 * @file plc_dbc.cpp
 * @brief `plc-dbc [--output FILE]`: the CAN database (DBC) of
 * can_protocol/ICD.md, from can_protocol's constants (firmware/tools/dbc.hpp);
 * can_protocol/plc.dbc is its output. `plc-dbc --decode LOG`: every frame of a
 * candump log decoded by the project's own codec (canp::decode_encoder,
 * decode_handle, decode_sto, decode_link_verdict), one CSV row per signal,
 * named as in the DBC, to hold a DBC tool's decoding against.
 * `plc-dbc --samples`: a candump log of frames encoded by canp::encode_* at
 * the ends of every field's range, field bus and link.
 * Exit 0; 1 when a decoded log holds a frame the codec refuses; 2 for bad
 * usage or a log or file that cannot be read or written.
 */
#include <array>
#include <cerrno>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>

#include "can_protocol/crc8.hpp"
#include "can_protocol/icd.hpp"
#include "can_protocol/link.hpp"
#include "firmware/app/cli.hpp"
#include "firmware/tools/bus_log_file.hpp"
#include "firmware/tools/dbc.hpp"

namespace {

constexpr const char* kUsage =
    "Usage: plc-dbc [--output FILE]\n"
    "       plc-dbc --decode LOG\n"
    "       plc-dbc --samples\n"
    "The CAN database (DBC) of can_protocol/ICD.md: the STO, encoder and handle\n"
    "SRDO pairs of the field bus and the verdict frames of the internal link,\n"
    "generated from can_protocol's constants (can_protocol/plc.dbc is this\n"
    "output).\n"
    "\n"
    "Options:\n"
    "  --output FILE    write the DBC to FILE instead of stdout\n"
    "  --decode LOG     decode every frame of the candump log LOG with the\n"
    "                   project's codec instead; one CSV row per signal:\n"
    "                   line,id,message,signal,raw,physical (signal names as in\n"
    "                   the DBC; an inverted frame's raw values are the NOT of\n"
    "                   the normal frame's, its physical values the normal's)\n"
    "  --samples        print a candump log of frames encoded by the codec at the\n"
    "                   ends of every field's range (field bus on vcan0, link\n"
    "                   frames on vcan1) instead\n"
    "  -h, --help       print this text and exit\n"
    "\n"
    "Exit status: 0 on success; 1 when --decode met a frame the codec refuses\n"
    "(an unknown COB-ID, a wrong DLC or format, a refused link frame or handle\n"
    "content: a row with signal \"refused\" names it); 2 for a bad command line,\n"
    "a log that cannot be read (its line number named) or an output that cannot\n"
    "be written.\n";

enum : int { kOptOutput = plc::cli::kLongOnly, kOptDecode, kOptSamples };

constexpr option kOptions[] = {
    {"output", required_argument, nullptr, kOptOutput},
    {"decode", required_argument, nullptr, kOptDecode},
    {"samples", no_argument, nullptr, kOptSamples},
    {"help", no_argument, nullptr, 'h'},
    {nullptr, 0, nullptr, 0},
};

constexpr plc::cli::Program kProgram{"plc-dbc", kUsage, "-:h", kOptions};

struct Options {
  const char* output{nullptr};
  const char* decode{nullptr};
  bool samples{false};
};

int parse(int argc, char** argv, Options& o) {
  const int status = plc::cli::parse(kProgram, argc, argv, [&o](int c, const char* arg) {
    if (c == kOptOutput) {
      o.output = arg;
    } else if (c == kOptDecode) {
      o.decode = arg;
    } else if (c == kOptSamples) {
      o.samples = true;
    } else {
      return plc::cli::unexpected(kProgram, arg);
    }
    return plc::cli::kProceed;
  });
  if (status != plc::cli::kProceed) {
    return status;
  }
  const int modes =
      (o.output != nullptr ? 1 : 0) + (o.decode != nullptr ? 1 : 0) + (o.samples ? 1 : 0);
  if (modes > 1) {
    return plc::cli::bad_usage(kProgram, "--output, --decode and --samples exclude each other");
  }
  return plc::cli::kProceed;
}

// ---------------------------------------------------------------- the DBC

int write_dbc(const char* path) {
  const std::string text = canp::dbc::dbc_text(canp::dbc::messages());
  std::FILE* out = path == nullptr ? stdout : std::fopen(path, "w");
  if (out == nullptr) {
    (void)std::fprintf(stderr, "plc-dbc: %s: %s\n", path, std::strerror(errno));
    return 2;
  }
  const bool written = std::fwrite(text.data(), 1U, text.size(), out) == text.size();
  const bool flushed = std::fflush(out) == 0;
  const bool closed = path == nullptr || std::fclose(out) == 0;
  if (!written || !flushed || !closed) {
    (void)std::fprintf(stderr, "plc-dbc: %s: %s\n", path == nullptr ? "stdout" : path,
                       std::strerror(errno != 0 ? errno : EIO));
    return 2;
  }
  return 0;
}

// ---------------------------------------------------------------- --decode

/// Writes the rows of one frame: line,id,message,signal,raw,physical.
class Rows {
 public:
  Rows(std::uint32_t line, std::uint32_t id, const char* message, bool inverted)
      : line_(line), id_(id), message_(message), inverted_(inverted) {}

  /// An unscaled unsigned field of @p bits bits: raw (NOT over its bits when inverted).
  void plain(const char* signal, std::uint64_t value, unsigned bits) const {
    const std::uint64_t mask = (std::uint64_t{1} << bits) - 1U;
    const std::uint64_t raw = inverted_ ? mask & ~value : value;
    (void)std::printf("%" PRIu32 ",0x%03" PRIX32 ",%s,%s,%" PRIu64 ",%" PRIu64 "\n", line_, id_,
                      message_, name(signal).c_str(), raw, value);
  }

  /// A signed field in units of 10^-@p decimals: physical in SI units.
  void scaled(const char* signal, std::int64_t value, int decimals) const {
    const std::int64_t raw = inverted_ ? -1 - value : value;  // NOT in two's complement
    const double physical = static_cast<double>(value) / std::pow(10.0, decimals);
    (void)std::printf("%" PRIu32 ",0x%03" PRIX32 ",%s,%s,%" PRId64 ",%.*f\n", line_, id_, message_,
                      name(signal).c_str(), raw, decimals, physical);
  }

  void refused(const char* why) const {
    (void)std::printf("%" PRIu32 ",0x%03" PRIX32 ",%s,refused,%s,\n", line_, id_, message_, why);
  }

 private:
  [[nodiscard]] std::string name(const char* signal) const {
    return std::string(signal) + (inverted_ ? "_inv" : "");
  }

  std::uint32_t line_;
  std::uint32_t id_;
  const char* message_;
  bool inverted_;
};

constexpr int kMicro = 6;  ///< micro-radians: 10^-6 rad
constexpr int kMilli = 3;  ///< milli-radians per second

/// The normal frame's payload of either half: the inverted half's bytes NOT-ed back.
std::array<std::uint8_t, hal::kClassicMaxPayload> normal_payload(const hal::CanFrame& f,
                                                                 bool inverted) {
  std::array<std::uint8_t, hal::kClassicMaxPayload> p{};
  for (std::size_t i = 0U; i < f.len && i < p.size(); ++i) {
    p[i] = inverted ? static_cast<std::uint8_t>(~f.data[i]) : f.data[i];
  }
  return p;
}

std::uint8_t crc_of(std::uint16_t normal_id, const std::uint8_t* payload, std::uint8_t dlc) {
  return canp::icd_crc(normal_id, payload, static_cast<std::size_t>(dlc - 1U));
}

void decode_encoder(std::size_t axis, const Rows& rows, const std::uint8_t* p) {
  const canp::EncoderSample s = canp::decode_encoder(p);
  const std::string prefix = "Enc" + std::to_string(axis);
  rows.scaled((prefix + "_Position").c_str(), s.position_urad, kMicro);
  rows.scaled((prefix + "_Velocity").c_str(), s.velocity_mrad_s, kMilli);
  rows.plain((prefix + "_Counter").c_str(), s.counter, 8U);
  rows.plain((prefix + "_CRC").c_str(), crc_of(canp::encoder_cob_id(axis), p, canp::kEncoderDlc),
             8U);
}

void decode_handle(const Rows& rows, const std::uint8_t* p) {
  const hal::Expected<canp::HandleSample, canp::HandleFault> s = canp::decode_handle(p);
  if (!s) {
    rows.refused(s.error() == canp::HandleFault::kUndefinedEnabling ? "undefined enabling value"
                                                                    : "reserved bit set");
    return;
  }
  rows.plain("Handle_Enabling", static_cast<std::uint8_t>(s.value().enabling), 8U);
  rows.plain("Handle_EstopHealthy", s.value().estop_healthy ? 1U : 0U, 1U);
  rows.plain("Handle_ResetPressed", s.value().reset_pressed ? 1U : 0U, 1U);
  rows.plain("Handle_Reserved", 0U, 6U);  // decode_handle refuses any other value
  rows.plain("Handle_Counter", s.value().counter, 8U);
  rows.plain("Handle_CRC", crc_of(canp::kHandleCobId, p, canp::kHandleDlc), 8U);
}

void decode_sto(const Rows& rows, const std::uint8_t* p) {
  const canp::StoSample s = canp::decode_sto(p);
  rows.plain("Sto_Command", s.command, 8U);
  rows.plain("Sto_PlcState", s.state, 8U);
  rows.plain("Sto_Counter", s.counter, 8U);
  rows.plain("Sto_CRC", crc_of(canp::kStoCobId, p, canp::kStoDlc), 8U);
}

void decode_link(const hal::CanFrame& f, const Rows& rows, bool from_a) {
  const hal::Expected<canp::LinkVerdict, canp::LinkFault> v = canp::decode_link_verdict(from_a, f);
  if (!v) {
    rows.refused(canp::link_fault_name(v.error()));
    return;
  }
  const std::string p = from_a ? "LinkA" : "LinkB";
  const canp::LinkVerdict& d = v.value();
  const auto bit = [&d](std::uint8_t mask) { return (d.bits & mask) != 0U ? 1U : 0U; };
  rows.plain((p + "_Counter").c_str(), d.counter, 8U);
  rows.plain((p + "_TcpSpeedOk").c_str(), bit(canp::kVerdictTcp), 1U);
  rows.plain((p + "_JointVelOk").c_str(), bit(canp::kVerdictJointVel), 1U);
  rows.plain((p + "_JointAccOk").c_str(), bit(canp::kVerdictJointAcc), 1U);
  rows.plain((p + "_MinDistanceOk").c_str(), bit(canp::kVerdictRelDist), 1U);
  rows.plain((p + "_ApproachVelOk").c_str(), bit(canp::kVerdictRelVel), 1U);
  rows.plain((p + "_InputsOk").c_str(), bit(canp::kVerdictInputs), 1U);
  rows.plain((p + "_HandleOk").c_str(), bit(canp::kVerdictHandle), 1U);
  rows.plain((p + "_VerdictReserved").c_str(), 0U, 1U);  // refused by the decoder otherwise
  rows.plain((p + "_PlcState").c_str(), d.state, 2U);
  rows.plain((p + "_OwnChecksOk").c_str(), d.wants_torque ? 1U : 0U, 1U);
  rows.plain((p + "_StateReserved").c_str(), 0U, 5U);
  rows.plain((p + "_Signature").c_str(), d.signature, 32U);
  rows.plain((p + "_CRC").c_str(),
             crc_of(static_cast<std::uint16_t>(f.id), f.data.data(), canp::kLinkDlc), 8U);
}

/// The SRDO a COB-ID belongs to: its normal COB-ID, DLC, message name; false if none.
struct Srdo {
  std::uint16_t normal_id{0U};
  std::uint8_t dlc{0U};
  std::string message;
  std::size_t axis{0U};  ///< 1..6 for an encoder, else 0
};

bool srdo_of(std::uint32_t id, Srdo& out) {
  for (std::size_t axis = 1U; axis <= canp::kAxisCount; ++axis) {
    const std::uint16_t enc = canp::encoder_cob_id(axis);
    if (id == enc || id == canp::inverted_cob_id(enc)) {
      out = Srdo{enc, canp::kEncoderDlc, "Encoder" + std::to_string(axis), axis};
      return true;
    }
  }
  if (id == canp::kHandleCobId || id == canp::inverted_cob_id(canp::kHandleCobId)) {
    out = Srdo{canp::kHandleCobId, canp::kHandleDlc, "Handle", 0U};
    return true;
  }
  if (id == canp::kStoCobId || id == canp::inverted_cob_id(canp::kStoCobId)) {
    out = Srdo{canp::kStoCobId, canp::kStoDlc, "Sto", 0U};
    return true;
  }
  return false;
}

/// One frame's rows. @return false when the codec refuses it
bool decode_frame(std::uint32_t line, const hal::CanFrame& f) {
  if (f.id == canp::kLinkVerdictA || f.id == canp::kLinkVerdictB) {
    const bool from_a = f.id == canp::kLinkVerdictA;
    const Rows rows(line, f.id, from_a ? "LinkVerdictA" : "LinkVerdictB", false);
    decode_link(f, rows, from_a);
    return canp::decode_link_verdict(from_a, f).has_value();
  }
  Srdo srdo;
  if (!srdo_of(f.id, srdo) || f.flags != 0U) {
    Rows(line, f.id, "-", false)
        .refused(f.flags != 0U ? "not a classic data frame" : "not an ICD COB-ID");
    return false;
  }
  const bool inverted = f.id != srdo.normal_id;
  const std::string message = srdo.message + (inverted ? "_inv" : "");
  const Rows rows(line, f.id, message.c_str(), inverted);
  if (f.len != srdo.dlc) {
    rows.refused("wrong DLC");
    return false;
  }
  const std::array<std::uint8_t, hal::kClassicMaxPayload> p = normal_payload(f, inverted);
  if (srdo.axis != 0U) {
    decode_encoder(srdo.axis, rows, p.data());
  } else if (srdo.normal_id == canp::kHandleCobId) {
    decode_handle(rows, p.data());
    return canp::decode_handle(p.data()).has_value();
  } else {
    decode_sto(rows, p.data());
  }
  return true;
}

int decode_log(const char* path) {
  static canp::LogReader reader;
  if (!reader.open(path)) {
    (void)std::fprintf(stderr, "plc-dbc: %s\n", reader.error().message.data());
    return 2;
  }
  (void)std::printf("line,id,message,signal,raw,physical\n");
  int status = 0;
  canp::LogRecord rec;
  canp::LogReader::Next next = reader.next(rec);
  for (; next == canp::LogReader::Next::record; next = reader.next(rec)) {
    if (!decode_frame(reader.line_number(), rec.frame)) {
      status = 1;
    }
  }
  if (next == canp::LogReader::Next::error) {
    (void)std::fprintf(stderr, "plc-dbc: %s: %s\n", path, reader.error().message.data());
    status = 2;
  }
  (void)reader.close();
  if (std::fflush(stdout) != 0) {
    (void)std::fprintf(stderr, "plc-dbc: cannot write the output: %s\n", std::strerror(errno));
    return 2;
  }
  return status;
}

// ---------------------------------------------------------------- --samples

/// Writes sample frames, one millisecond apart.
class SampleLog {
 public:
  explicit SampleLog(canp::LogWriter& writer) : writer_(writer) {}

  void frame(const hal::CanFrame& f, const char* iface) {
    canp::LogRecord rec;
    rec.seconds = kFirstSecond + ms_ / 1000U;
    rec.nanoseconds = static_cast<std::uint32_t>((ms_ % 1000U) * 1000000U);
    (void)std::snprintf(rec.iface.data(), rec.iface.size(), "%s", iface);
    rec.frame = f;
    ok_ = writer_.write(rec) && ok_;
    ++ms_;
  }
  void pair(const canp::FramePair& p) {
    frame(p.normal, "vcan0");
    frame(p.inverted, "vcan0");
  }
  [[nodiscard]] bool ok() const { return ok_; }

 private:
  static constexpr std::uint64_t kFirstSecond = 1700000000U;
  canp::LogWriter& writer_;
  std::uint64_t ms_{0U};
  bool ok_{true};
};

void encoder_samples(SampleLog& log) {
  using I32 = std::numeric_limits<std::int32_t>;
  using I16 = std::numeric_limits<std::int16_t>;
  const canp::EncoderSample samples[] = {
      {0, 0, 0U},
      {I32::min(), I16::min(), 255U},
      {I32::max(), I16::max(), 1U},
      {-1, -1, 128U},
      {1570796, -1234, 7U},  // the ICD's worked example
      {-3141593, 2500, 42U},
  };
  for (std::size_t axis = 1U; axis <= canp::kAxisCount; ++axis) {
    for (const canp::EncoderSample& s : samples) {
      canp::FramePair p;
      if (canp::encode_encoder(axis, s, p)) {
        log.pair(p);
      }
    }
  }
}

void handle_samples(SampleLog& log) {
  const canp::Enabling enablings[] = {canp::Enabling::kReleased, canp::Enabling::kEnabled,
                                      canp::Enabling::kPanic};
  std::uint8_t counter = 250U;  // runs over 255 to 0
  for (const canp::Enabling e : enablings) {
    for (unsigned buttons = 0U; buttons < 4U; ++buttons) {
      canp::FramePair p;
      canp::encode_handle(
          canp::HandleSample{e, (buttons & 1U) != 0U, (buttons & 2U) != 0U, counter}, p);
      log.pair(p);
      ++counter;
    }
  }
}

void sto_samples(SampleLog& log) {
  const std::uint8_t commands[] = {canp::kTorquePermitted, canp::kSafeTorqueOff, 0x5AU, 0xFFU};
  const canp::PlcState states[] = {canp::PlcState::kRun, canp::PlcState::kTripped,
                                   canp::PlcState::kFault, canp::PlcState::kStartup};
  std::uint8_t counter = 0U;
  for (const std::uint8_t c : commands) {
    for (const canp::PlcState s : states) {
      canp::FramePair p;
      canp::encode_sto(canp::StoSample{c, canp::state_byte(s), counter}, p);
      log.pair(p);
      counter = static_cast<std::uint8_t>(counter + 37U);
    }
  }
}

void link_samples(SampleLog& log) {
  const std::uint32_t signatures[] = {0U, 0xFFFFFFFFU, 0x12345678U, 0x80000001U};
  std::uint8_t counter = 200U;
  for (const bool from_a : {true, false}) {
    // No bit, all bits, then each bit alone.
    for (unsigned k = 0U; k < 9U; ++k) {
      canp::LinkVerdict v;
      v.counter = counter;
      v.bits = k == 0U   ? std::uint8_t{0U}
               : k == 1U ? canp::kVerdictAllSafe
                         : static_cast<std::uint8_t>(1U << (k - 2U));
      v.state = static_cast<std::uint8_t>(k % 4U);
      v.wants_torque = (k % 2U) == 1U;
      v.signature = signatures[k % 4U];
      log.frame(canp::encode_link_verdict(from_a, v), "vcan1");
      counter = static_cast<std::uint8_t>(counter + 13U);
    }
  }
}

int write_samples() {
  static canp::LogWriter writer;
  if (!writer.attach(stdout)) {
    (void)std::fprintf(stderr, "plc-dbc: %s\n", writer.error().message.data());
    return 2;
  }
  SampleLog log(writer);
  encoder_samples(log);
  handle_samples(log);
  sto_samples(log);
  link_samples(log);
  if (!writer.close() || !log.ok()) {
    (void)std::fprintf(stderr, "plc-dbc: %s\n", writer.error().message.data());
    return 2;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  const int parsed = parse(argc, argv, opt);
  if (parsed != plc::cli::kProceed) {
    return parsed;
  }
  if (opt.decode != nullptr) {
    return decode_log(opt.decode);
  }
  if (opt.samples) {
    return write_samples();
  }
  return write_dbc(opt.output);
}
