/**
 * @file dbc.cpp
 * @brief The ICD's messages and signals, and their DBC text (Vector's DBC
 * format as canmatrix, cantools and the Vector tools read it: BU_, BO_, SG_,
 * CM_, BA_DEF_, BA_, VAL_, in that order).
 */
#include "firmware/tools/dbc.hpp"

#include <bit>
#include <limits>

#include "can_protocol/icd.hpp"
#include "can_protocol/link.hpp"
#include "firmware/config/cell_config.hpp"

namespace canp::dbc {
namespace {

constexpr std::uint8_t kBitsPerByte = 8U;
constexpr std::uint8_t kMicro = 6U;  ///< micro-radians: 10^-6
constexpr std::uint8_t kMilli = 3U;  ///< milli-radians per second: 10^-3

/// A field of the normal frame, physical = 10^-decimals * raw.
Signal field(const std::string& name, std::uint8_t start_bit, std::uint8_t length_bits,
             bool is_signed, std::uint8_t decimals, const char* unit, std::string comment) {
  Signal s;
  s.name = name;
  s.start_bit = start_bit;
  s.length_bits = length_bits;
  s.is_signed = is_signed;
  s.decimals = decimals;
  s.unit = unit;
  const std::uint64_t mask = raw_mask(s);
  if (is_signed) {
    s.min_units = -static_cast<std::int64_t>((mask >> 1U) + 1U);
    s.max_units = static_cast<std::int64_t>(mask >> 1U);
  } else {
    s.min_units = 0;
    s.max_units = static_cast<std::int64_t>(mask);
  }
  s.comment = std::move(comment);
  return s;
}

/// An unsigned field of whole bytes or bits without scale.
Signal plain(const std::string& name, std::uint8_t start_bit, std::uint8_t length_bits,
             std::string comment) {
  return field(name, start_bit, length_bits, false, 0U, "", std::move(comment));
}

/// A field whose only defined values are @p lo..@p hi (the rest is refused or reserved).
Signal ranged(const std::string& name, std::uint8_t start_bit, std::uint8_t length_bits,
              std::int64_t lo, std::int64_t hi, std::string comment) {
  Signal s = plain(name, start_bit, length_bits, std::move(comment));
  s.min_units = lo;
  s.max_units = hi;
  return s;
}

std::vector<ValueName> plc_state_values() {
  return {{state_byte(PlcState::kRun), "Run"},
          {state_byte(PlcState::kTripped), "Tripped"},
          {state_byte(PlcState::kFault), "Fault"},
          {state_byte(PlcState::kStartup), "Startup"}};
}

std::string crc_comment(std::uint8_t data_bytes) {
  return "CRC-8/AUTOSAR (polynomial 0x2F, initial value 0xFF, final XOR 0xFF) over the normal "
         "frame's COB-ID (low byte, high byte) and bytes 0.." +
         std::to_string(data_bytes - 1U) + "; a frame whose CRC is wrong is rejected.";
}

std::string hex_id(std::uint16_t id) {
  char text[8] = {};
  (void)std::snprintf(text, sizeof text, "0x%03X", static_cast<unsigned>(id));
  return text;
}

std::uint8_t crc_start(std::uint8_t dlc) {
  return static_cast<std::uint8_t>((dlc - 1U) * kBitsPerByte);
}

std::vector<Signal> encoder_signals(const std::string& p) {
  return {
      field(p + "_Position", 0U, 32U, true, kMicro, "rad",
            "Joint position: int32 in micro-radians (bytes 0..3)."),
      field(p + "_Velocity", 32U, 16U, true, kMilli, "rad/s",
            "Joint velocity measured by the drive: int16 in milli-radians per second (bytes "
            "4..5)."),
      plain(p + "_Counter", 48U, 8U,
            "Cycle counter (byte 6): all axes send the same value in the same cycle; the next "
            "accepted pair carries the previous counter + 1 modulo 256."),
      plain(p + "_CRC", crc_start(kEncoderDlc), 8U, crc_comment(kEncoderDlc - 1U)),
  };
}

std::vector<Signal> handle_signals() {
  Signal enabling =
      ranged("Handle_Enabling", 0U, 8U, 0, static_cast<std::uint8_t>(Enabling::kPanic),
             "Enabling device (byte 0); any other value is invalid_content.");
  enabling.values = {{static_cast<std::uint8_t>(Enabling::kReleased), "Released"},
                     {static_cast<std::uint8_t>(Enabling::kEnabled), "Enabled"},
                     {static_cast<std::uint8_t>(Enabling::kPanic), "Panic"}};
  Signal estop = plain("Handle_EstopHealthy", 8U, 1U,
                       "Emergency stop healthy (byte 1 bit 0): 1 = not pressed.");
  estop.values = {{0U, "Pressed"}, {1U, "Healthy"}};
  Signal reset = plain("Handle_ResetPressed", 9U, 1U, "Reset button (byte 1 bit 1): 1 = pressed.");
  reset.values = {{0U, "Released"}, {1U, "Pressed"}};
  return {
      enabling,
      estop,
      reset,
      ranged("Handle_Reserved", 10U, 6U, 0, 0,
             "Bits 2..7 of byte 1: must be zero, else invalid_content."),
      plain("Handle_Counter", 16U, 8U, "Cycle counter of the handle (byte 2)."),
      plain("Handle_CRC", crc_start(kHandleDlc), 8U, crc_comment(kHandleDlc - 1U)),
  };
}

std::vector<Signal> sto_signals() {
  Signal command = plain("Sto_Command", 0U, 8U,
                         "STO command (byte 0): 0xA5 torque permitted (STO released); 0x00 and "
                         "any other value mean safe torque off.");
  command.values = {{kSafeTorqueOff, "SafeTorqueOff"}, {kTorquePermitted, "TorquePermitted"}};
  Signal state = ranged("Sto_PlcState", 8U, 8U, 0, state_byte(PlcState::kStartup),
                        "PLC state (byte 1); a larger value is invalid_content.");
  state.values = plc_state_values();
  return {
      command,
      state,
      plain("Sto_Counter", 16U, 8U,
            "The cycle counter of the encoder data this decision was made on (byte 2)."),
      plain("Sto_CRC", crc_start(kStoDlc), 8U, crc_comment(kStoDlc - 1U)),
  };
}

/// Byte 1 of a verdict frame: one signal per verdict bit, named by link.hpp's bits.
void add_verdict_bits(const std::string& p, std::vector<Signal>& out) {
  struct Bit {
    std::uint8_t mask;
    const char* name;
    const char* what;
  };
  const Bit bits[] = {
      {kVerdictTcp, "_TcpSpeedOk", "TCP speed"},
      {kVerdictJointVel, "_JointVelOk", "joint velocities"},
      {kVerdictJointAcc, "_JointAccOk", "joint accelerations"},
      {kVerdictRelDist, "_MinDistanceOk", "minimum distance"},
      {kVerdictRelVel, "_ApproachVelOk", "approach velocity"},
      {kVerdictInputs, "_InputsOk", "inputs: all six axes of the cycle accepted and plausible"},
      {kVerdictHandle, "_HandleOk",
       "handle: a pair not older than SCT, enabling in the middle, e-stop healthy"},
  };
  for (const Bit& b : bits) {
    const auto bit = static_cast<std::uint8_t>(std::countr_zero(b.mask));
    Signal s = plain(
        p + b.name, static_cast<std::uint8_t>(kBitsPerByte + bit), 1U,
        std::string("Verdict bit ") + std::to_string(bit) + " of byte 1, 1 = ok: " + b.what + ".");
    s.values = {{0U, "NotOk"}, {1U, "Ok"}};
    out.push_back(s);
  }
  const auto reserved =
      static_cast<std::uint8_t>(std::countr_zero(static_cast<std::uint8_t>(~kVerdictAllSafe)));
  out.push_back(ranged(p + "_VerdictReserved", static_cast<std::uint8_t>(kBitsPerByte + reserved),
                       1U, 0, 0, "Bit 7 of byte 1: zero, else the frame is rejected."));
}

std::vector<Signal> link_signals(const std::string& p) {
  std::vector<Signal> out;
  out.push_back(
      plain(p + "_Counter", 0U, 8U, "The encoder cycle counter k the verdict is for (byte 0)."));
  add_verdict_bits(p, out);
  Signal state = plain(p + "_PlcState", 16U, 2U, "The sender's PLC state (byte 2 bits 0-1).");
  state.values = plc_state_values();
  out.push_back(state);
  Signal own = plain(p + "_OwnChecksOk", 18U, 1U,
                     "Byte 2 bit 2: all of the sender's own verdict bits were ok.");
  own.values = {{0U, "NotOk"}, {1U, "Ok"}};
  out.push_back(own);
  out.push_back(ranged(p + "_StateReserved", 19U, 5U, 0, 0,
                       "Bits 3-7 of byte 2: zero, else the frame is rejected."));
  out.push_back(plain(p + "_Signature", 24U, 32U,
                      "The sender's configuration signature, CRC-32 of the cell (docs/CONFIG.md), "
                      "bytes 3..6."));
  out.push_back(plain(p + "_CRC", crc_start(kLinkDlc), 8U, crc_comment(kLinkDlc - 1U)));
  return out;
}

/// The inverted half of a normal signal: the same bits, NOT undone by factor and offset.
Signal inverted_signal(const Signal& n) {
  Signal s = n;
  s.name = n.name + "_inv";
  const auto mask = static_cast<std::int64_t>(raw_mask(n));
  // NOT(raw) = mask - raw (unsigned) or -1 - raw (signed): raw_normal = c - raw_inverted.
  const std::int64_t c = n.is_signed ? -1 : mask;
  s.factor_units = -n.factor_units;
  s.offset_units = n.factor_units * c + n.offset_units;
  for (ValueName& v : s.values) {
    v.raw = static_cast<std::uint32_t>(static_cast<std::uint64_t>(mask) - v.raw);
  }
  s.comment = "Bitwise NOT of " + n.name +
              " (this frame is the inverted half of its pair); factor and offset undo the NOT, "
              "so the physical value is the normal frame's. " +
              n.comment;
  return s;
}

Message inverted_message(const Message& n, const char* sender) {
  Message m;
  m.id = inverted_cob_id(n.id);
  m.name = n.name + "_inv";
  m.dlc = n.dlc;
  m.sender = sender;
  m.receivers = n.receivers;
  m.inverted = true;
  m.partner_id = n.id;
  m.comment = "Inverted frame of the SRDO pair " + hex_id(n.id) + "/" + hex_id(m.id) +
              ": every data byte is the bitwise NOT of " + hex_id(n.id) +
              "'s. Its signals have the normal frame's bits with factor and offset that undo "
              "the NOT, so they show " +
              hex_id(n.id) +
              "'s physical values; a receiver accepts the pair only when inverted[i] == "
              "~normal[i] for every byte.";
  for (const Signal& s : n.signals) {
    m.signals.push_back(inverted_signal(s));
  }
  return m;
}

Message normal_message(std::uint16_t id, std::string name, std::uint8_t dlc, const char* sender,
                       std::vector<const char*> receivers, std::string comment,
                       std::vector<Signal> signals) {
  Message m;
  m.id = id;
  m.name = std::move(name);
  m.dlc = dlc;
  m.sender = sender;
  m.receivers = std::move(receivers);
  m.partner_id =
      id == kLinkVerdictA || id == kLinkVerdictB ? std::uint16_t{0U} : inverted_cob_id(id);
  m.comment = std::move(comment);
  m.signals = std::move(signals);
  return m;
}

void add_pair(std::vector<Message>& out, const Message& normal, const char* inverted_sender) {
  out.push_back(normal);
  out.push_back(inverted_message(normal, inverted_sender));
}

std::string pair_comment(const char* srdo, std::uint16_t id, const std::string& what) {
  return std::string(srdo) + ", normal frame: " + what + ". Its inverted frame is " +
         hex_id(inverted_cob_id(id)) +
         "; a receiver accepts the pair when both arrive at most SRVT apart with the right DLC, "
         "CRC and counter (can_protocol/ICD.md).";
}

// ---------------------------------------------------------------- DBC text

std::string num(unsigned value) {
  return std::to_string(value);
}

std::string receivers_text(const Message& m) {
  std::string text;
  for (const char* r : m.receivers) {
    text += text.empty() ? "" : ",";
    text += r;
  }
  return text;
}

void append_messages(std::string& out, const std::vector<Message>& all) {
  for (const Message& m : all) {
    out += "BO_ " + num(m.id) + " " + m.name + ": " + num(m.dlc) + " " + m.sender + "\n";
    const std::string receivers = receivers_text(m);
    for (const Signal& s : m.signals) {
      out += " SG_ " + s.name + " : " + num(s.start_bit) + "|" + num(s.length_bits) + "@1" +
             (s.is_signed ? "-" : "+") + " (" + decimal_text(s.factor_units, s.decimals) + "," +
             decimal_text(s.offset_units, s.decimals) + ") [" +
             decimal_text(s.min_units, s.decimals) + "|" + decimal_text(s.max_units, s.decimals) +
             "] \"" + s.unit + "\" " + receivers + "\n";
    }
    out += "\n";
  }
}

void append_comments(std::string& out, const std::vector<Message>& all) {
  out +=
      "CM_ \"The field bus and the internal link of can_protocol/ICD.md (version 1), as the "
      "project's codec (can_protocol/icd.hpp, link.hpp) encodes them. Generated by "
      "build/bin/plc-dbc; tests/cli/dbc.sh fails when this file differs from its output.\";\n";
  out += "CM_ BU_ DRIVES \"The robot's six drives: each sends its axis's encoder pair.\";\n";
  out += "CM_ BU_ HANDLE \"The hand-guiding handle: enabling device, e-stop, reset.\";\n";
  out += "CM_ BU_ PLC_A \"Safety PLC channel A: sends the normal STO frame and verdict A.\";\n";
  out += "CM_ BU_ PLC_B \"Safety PLC channel B: sends the inverted STO frame and verdict B.\";\n";
  for (const Message& m : all) {
    out += "CM_ BO_ " + num(m.id) + " \"" + m.comment + "\";\n";
  }
  for (const Message& m : all) {
    for (const Signal& s : m.signals) {
      out += "CM_ SG_ " + num(m.id) + " " + s.name + " \"" + s.comment + "\";\n";
    }
  }
}

void append_attributes(std::string& out, const std::vector<Message>& all) {
  out += "BA_DEF_  \"BusType\" STRING ;\n";
  out += "BA_DEF_  \"DBName\" STRING ;\n";
  out += "BA_DEF_ BO_  \"GenMsgCycleTime\" INT 0 65535;\n";
  out += "BA_DEF_DEF_  \"BusType\" \"CAN\";\n";
  out += "BA_DEF_DEF_  \"DBName\" \"\";\n";
  out += "BA_DEF_DEF_  \"GenMsgCycleTime\" 0;\n";
  out += "BA_ \"BusType\" \"CAN\";\n";
  out += "BA_ \"DBName\" \"plc_icd\";\n";
  // Every producer sends once per cycle; the cell may set 2 to 20 ms, this is the default.
  const std::uint32_t cycle_ms = plc::CycleConfig{}.period_us / 1000U;
  for (const Message& m : all) {
    out += "BA_ \"GenMsgCycleTime\" BO_ " + num(m.id) + " " + std::to_string(cycle_ms) + ";\n";
  }
}

void append_values(std::string& out, const std::vector<Message>& all) {
  for (const Message& m : all) {
    for (const Signal& s : m.signals) {
      if (s.values.empty()) {
        continue;
      }
      out += "VAL_ " + num(m.id) + " " + s.name;
      for (const ValueName& v : s.values) {
        out += " " + std::to_string(v.raw) + " \"" + v.name + "\"";
      }
      out += " ;\n";
    }
  }
}

}  // namespace

std::vector<Message> messages() {
  const std::vector<const char*> plcs = {kPlcA, kPlcB};
  std::vector<Message> out;
  add_pair(out,
           normal_message(kStoCobId, "Sto", kStoDlc, kPlcA, {kDrives},
                          pair_comment("SRDO 1", kStoCobId,
                                       "the STO command, sent every cycle by channel A from its "
                                       "own decision (the inverted frame by channel B from its "
                                       "own). A drive permits torque only while it holds a "
                                       "valid pair with Sto_Command 0xA5 not older than SCT"),
                          sto_signals()),
           kPlcB);
  for (std::size_t axis = 1U; axis <= kAxisCount; ++axis) {
    const std::uint16_t id = encoder_cob_id(axis);
    const std::string j = std::to_string(axis);
    add_pair(out,
             normal_message(id, "Encoder" + j, kEncoderDlc, kDrives, plcs,
                            pair_comment(("SRDO " + std::to_string(axis + 1U)).c_str(), id,
                                         "the encoder of axis " + j + ", sent by its drive"),
                            encoder_signals("Enc" + j)),
             kDrives);
  }
  add_pair(out,
           normal_message(kHandleCobId, "Handle", kHandleDlc, kHandle, plcs,
                          pair_comment("SRDO 8", kHandleCobId, "the hand-guiding handle"),
                          handle_signals()),
           kHandle);
  const char* link_note =
      " Internal link bus (bus.link, vcan1 by default), not the field bus: the project's own "
      "protocol between the two channels, one frame per cycle and channel (no inverted frame). "
      "It is the sender's verdict for cycle k, its heartbeat and its configuration signature.";
  out.push_back(normal_message(kLinkVerdictA, "LinkVerdictA", kLinkDlc, kPlcA, {kPlcB},
                               std::string("Verdict of channel A.") + link_note,
                               link_signals("LinkA")));
  out.push_back(normal_message(kLinkVerdictB, "LinkVerdictB", kLinkDlc, kPlcB, {kPlcA},
                               std::string("Verdict of channel B.") + link_note,
                               link_signals("LinkB")));
  return out;
}

std::uint64_t raw_mask(const Signal& s) {
  return s.length_bits >= 64U ? std::numeric_limits<std::uint64_t>::max()
                              : (std::uint64_t{1} << s.length_bits) - 1U;
}

std::int64_t extract_raw(const Signal& s, const std::uint8_t* data) {
  if (s.length_bits == 0U || s.length_bits > 64U) {
    return 0;  // no signal of the ICD; keeps the sign bit's shift defined
  }
  std::uint64_t raw = 0U;
  for (std::uint8_t i = 0U; i < s.length_bits; ++i) {
    const auto bit = static_cast<std::uint32_t>(s.start_bit + i);
    const std::uint64_t value = (data[bit / kBitsPerByte] >> (bit % kBitsPerByte)) & 1U;
    raw |= value << i;
  }
  const std::uint64_t sign = std::uint64_t{1} << (s.length_bits - 1U);
  if (s.is_signed && (raw & sign) != 0U) {
    raw |= ~raw_mask(s);  // sign-extend: two's complement of length_bits
  }
  return static_cast<std::int64_t>(raw);
}

std::int64_t physical_units(const Signal& s, std::int64_t raw) {
  return s.factor_units * raw + s.offset_units;
}

std::string decimal_text(std::int64_t units, std::uint8_t decimals) {
  // The magnitude as unsigned, two's complement: -INT64_MIN does not fit an int64.
  std::uint64_t magnitude = static_cast<std::uint64_t>(units);
  if (units < 0) {
    magnitude = ~magnitude + 1U;
  }
  std::string digits = std::to_string(magnitude);
  if (digits.size() <= decimals) {
    digits.insert(0U, decimals + 1U - digits.size(), '0');
  }
  std::string text = digits.substr(0U, digits.size() - decimals);
  std::string fraction = digits.substr(digits.size() - decimals);
  while (!fraction.empty() && fraction.back() == '0') {
    fraction.pop_back();
  }
  if (!fraction.empty()) {
    text += "." + fraction;
  }
  return (units < 0 ? "-" : "") + text;
}

std::string dbc_text(const std::vector<Message>& all) {
  std::string out;
  out += "VERSION \"can_protocol/ICD.md version 1\"\n\n";
  out +=
      "NS_ :\n\tNS_DESC_\n\tCM_\n\tBA_DEF_\n\tBA_\n\tVAL_\n\tCAT_DEF_\n\tCAT_\n\tFILTER\n"
      "\tBA_DEF_DEF_\n\tEV_DATA_\n\tENVVAR_DATA_\n\tSGTYPE_\n\tSGTYPE_VAL_\n\tBA_DEF_SGTYPE_\n"
      "\tBA_SGTYPE_\n\tSIG_TYPE_REF_\n\tVAL_TABLE_\n\tSIG_GROUP_\n\tSIG_VALTYPE_\n\tSIGTYPE_"
      "VALTYPE_\n"
      "\tBO_TX_BU_\n\tBA_DEF_REL_\n\tBA_REL_\n\tBA_DEF_DEF_REL_\n\tBU_SG_REL_\n\tBU_EV_REL_\n"
      "\tBU_BO_REL_\n\tSG_MUL_VAL_\n\n";
  out += "BS_:\n\n";
  out += std::string("BU_: ") + kDrives + " " + kHandle + " " + kPlcA + " " + kPlcB + "\n\n";
  append_messages(out, all);
  append_comments(out, all);
  append_attributes(out, all);
  append_values(out, all);
  return out;
}

}  // namespace canp::dbc
