/**
 * @file options.cpp
 * @brief can-inject's command line (getopt_long, as every program of the
 * project: firmware/app/cli.hpp) and its help.
 */
#include "tests/inject/options.hpp"

#include <getopt.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <string_view>

#include "firmware/app/cli.hpp"

namespace inject {
namespace {

/// Longest interface name (IFNAMSIZ - 1).
constexpr std::size_t kMaxIfName = 15U;

bool parse_rate(const std::string& s, double& p) {
  if (s.empty() || s.find_first_not_of("0123456789.eE-+") != std::string::npos) {
    return false;
  }
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || !std::isfinite(v) || v < 0.0 || v > 1.0) {
    return false;
  }
  p = v;
  return true;
}

bool parse_u64(const std::string& s, std::uint64_t& v) {
  if (s.empty() || s.size() > 20U || s.find_first_not_of("0123456789") != std::string::npos) {
    return false;
  }
  char* end = nullptr;
  errno = 0;
  const unsigned long long x = std::strtoull(s.c_str(), &end, 10);
  if (errno != 0 || end != s.c_str() + s.size()) {
    return false;
  }
  v = x;
  return true;
}

bool check_ifname(const char* option, const std::string& name, std::string& error) {
  if (name.empty() || name.size() > kMaxIfName || name.find('/') != std::string::npos ||
      name.find_first_of(" \t\n") != std::string::npos) {
    error = std::string(option) + " '" + name +
            "' is not an interface name (1..15 characters, e.g. vcan0)";
    return false;
  }
  return true;
}

enum : int {
  kOptRobot = plc::cli::kLongOnly,
  kOptPlc,
  kOptLog,
  kOptSeed,
  kOptRandomRate,
  kOptRandomKinds,
  kOptStartDelay,
};

constexpr option kOptions[] = {
    {"robot", required_argument, nullptr, kOptRobot},
    {"plc", required_argument, nullptr, kOptPlc},
    {"log", required_argument, nullptr, kOptLog},
    {"seed", required_argument, nullptr, kOptSeed},
    {"random-rate", required_argument, nullptr, kOptRandomRate},
    {"random-kinds", required_argument, nullptr, kOptRandomKinds},
    {"start-delay-s", required_argument, nullptr, kOptStartDelay},
    {"help", no_argument, nullptr, 'h'},
    {nullptr, 0, nullptr, 0},
};

/// What the options said beyond Options itself.
struct Given {
  bool kinds{false};
  bool rate{false};
};

/// One option (getopt value @p c) or FAULT word (plc::cli::kOperand) into @p o.
bool apply(int c, const std::string& value, Options& o, Given& given, std::string& error) {
  std::string why;
  switch (c) {
    case kOptRobot:
      o.robot_if = value;
      return check_ifname("--robot", value, error);
    case kOptPlc:
      o.plc_if = value;
      return check_ifname("--plc", value, error);
    case kOptLog:
      if (value.empty()) {
        error = "--log needs a file name";
        return false;
      }
      o.log_path = value == "-" ? "" : value;
      return true;
    case kOptSeed:
      o.seed_given = true;
      if (!parse_u64(value, o.seed)) {
        error = "--seed '" + value + "' is not an unsigned 64-bit decimal integer";
        return false;
      }
      return true;
    case kOptRandomRate:
      given.rate = true;
      if (!parse_rate(value, o.random_rate)) {
        error = "--random-rate '" + value + "' is not a probability 0..1 (e.g. 0.01)";
        return false;
      }
      return true;
    case kOptRandomKinds:
      given.kinds = true;
      return parse_random_kinds(value, o.random_kinds, error);
    case kOptStartDelay:
      if (!parse_seconds(value, o.start_delay_us, why)) {
        error = "--start-delay-s '" + value + "' " + why;
        return false;
      }
      return true;
    default: {
      FaultSpec spec;
      if (!parse_fault(value, spec, error)) {
        return false;
      }
      o.faults.push_back(std::move(spec));
      return true;
    }
  }
}

/// The rules between options, once all are read.
bool consistent(const Options& o, const Given& given, std::string& error) {
  if (o.robot_if.empty() || o.plc_if.empty()) {
    error = std::string(o.robot_if.empty() ? "--robot" : "--plc") + " IF is required";
    return false;
  }
  if (o.robot_if == o.plc_if) {
    error = "--robot and --plc are both '" + o.robot_if +
            "': they must be two interfaces (the injector sits between them)";
    return false;
  }
  if (given.kinds && !given.rate) {
    error = "--random-kinds needs --random-rate P";
    return false;
  }
  return true;
}

const plc::cli::Program kProgram{"can-inject", usage_text(), "-:h", kOptions};

}  // namespace

ParseOutcome parse_options(const std::vector<std::string>& args, Options& out, std::string& error) {
  Options o;
  o.args = args;
  Given given;
  // getopt_long wants a mutable argv with the program's name first.
  std::vector<std::string> words{"can-inject"};
  words.insert(words.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& w : words) {
    argv.push_back(w.data());
  }
  argv.push_back(nullptr);
  const int argc = static_cast<int>(words.size());
  optind = 0;  // glibc: start afresh (parse_options may run more than once)
  opterr = 0;
  for (int c = getopt_long(argc, argv.data(), kProgram.optstring, kOptions, nullptr); c != -1;
       c = getopt_long(argc, argv.data(), kProgram.optstring, kOptions, nullptr)) {
    if (c == 'h') {
      return ParseOutcome::kHelp;
    }
    if (c == '?' || c == ':') {
      char message[plc::cli::kMessageCapacity] = {};
      plc::cli::option_message(kProgram, c, argv.data(), message);
      error = message;
      return ParseOutcome::kError;
    }
    if (!apply(c, optarg, o, given, error)) {
      return ParseOutcome::kError;
    }
  }
  // What follows "--" is FAULT words only.
  for (int i = optind; i < argc; ++i) {
    if (!apply(plc::cli::kOperand, argv[static_cast<std::size_t>(i)], o, given, error)) {
      return ParseOutcome::kError;
    }
  }
  if (!consistent(o, given, error)) {
    return ParseOutcome::kError;
  }
  out = std::move(o);
  return ParseOutcome::kRun;
}

const char* usage_text() {
  return R"(Usage: can-inject --robot IF --plc IF [--log FILE] [--seed N] [--random-rate P]
                  [--random-kinds k1,k2,...] [--start-delay-s S] FAULT...
A CAN fault injector between two interfaces: forwards every frame both ways,
like a wire, and injects the FAULTs (--help: every FAULT word and the log).

Options:
  --robot IF           the robot-side interface (e.g. vcan2)
  --plc IF             the PLC-side interface (e.g. vcan0)
  --log FILE           the injection log (JSON lines; default: standard output)
  --seed N             random mode's seed (unsigned 64-bit; default 1)
  --random-rate P      random mode: each forwarded frame, with probability P
                       (0..1), gets one fault drawn from --random-kinds
  --random-kinds LIST  comma-separated, from: drop, duplicate, flip (a random
                       bit of a random data byte), delay (uniform 1..5 ms) or
                       delay:MS, replay (N = 1) or replay:N, reorder
                       (default: drop,duplicate,flip,delay)
  --start-delay-s S    the fault times' origin is S seconds after the start
                       (default 0); nothing is injected before it
  -h, --help           print this text, every FAULT word and the log, and exit

Exit status: 0 after SIGINT or SIGTERM (the log flushed, the stop record
written); 1 when an interface cannot be opened or the log cannot be written;
2 for bad arguments.
)";
}

const char* help_text() {
  static const std::string text = std::string(usage_text()) + R"(
It forwards every frame received on --robot to --plc and every frame
received on --plc to --robot, like a wire, and injects the FAULTs. The robot
side carries the encoders (0x103..0x10E) and the handle (0x10F/0x110), the
PLC side the STO halves (0x101 from channel A, 0x102 from channel B). The
internal link can be bridged the same way (--robot = channel A's link
interface, --plc = channel B's: 0x181 travels robot->plc, 0x182 plc->robot).
Every fault applies to the frames of its COB-ID in whichever direction they
travel. Only standard identifiers match a COB-ID (an extended frame is
another identifier); CAN FD and remote frames are forwarded too; error
frames are never forwarded (a wire carries none as frames).

FAULT words (T = START, D = DURATION: seconds since the origin, decimal,
at most 6 decimals; COB = a standard COB-ID in hex, 0x000..0x7FF). A window
is [T, T+D): a frame at T is in it, one at T+D is not. Without +D a fault
takes one frame: the first frame of its COB-ID at or after T.
  drop:COB@T[+D]              drop the frames of COB
  delay:COB:MS@T[+D]          hold the frames of COB for MS milliseconds
                              (decimal, > 0), then forward them
  duplicate:COB@T[+D]         forward and send each frame a second time
                              right after
  replay:COB:N@T[+D]          forward, and send in addition the frame of COB
                              seen N (1..256) frames earlier (a valid old
                              frame: unintended repetition, stale data)
  reorder:COB@T               hold one frame of COB and send it right after
                              the next frame of COB (a swap)
  flip:COB:BYTE:BIT@T[+D]     flip bit BIT (0..7) of data byte BYTE
                              (0-based; 7 = an encoder's CRC byte, 3 = the
                              handle's or STO's) of the frames of COB only
                              (one frame of a pair: use its normal or its
                              inverted COB-ID)
  forge-stale:COB@T           after the next genuine pair of the SRDO whose
                              normal COB-ID is COB (0x101, 0x103, ..., 0x10F),
                              send a forged pair (normal + inverted frame,
                              valid inversion and CRC) made of that pair's
                              payload with the counter - 3 (stale)
  readdress:COB:NEWCOB@T[+D]  send the frames of COB as NEWCOB instead,
                              payload untouched (the CRC covers the COB-ID:
                              receivers must reject them); when frames of
                              NEWCOB were seen travelling the other way (e.g.
                              0x10F as 0x101), the frame is also sent back on
                              its own side, to NEWCOB's receivers, as one
                              real bus would carry it to every node
  insert:COB:HEXDATA@T        send one frame COB#HEXDATA (0..8 bytes), e.g.
                              insert:0x111:0011223344556677@2, on the side
                              frames of COB were last seen travelling to
                              (the PLC side when none was seen)
  silence:COB[,COB...]@T[+D]  drop every frame of those COB-IDs (a silenced
                              producer, e.g. silence:0x103,0x104@2+1);
                              without +D one frame of each
  silence-all@T[+D]           drop every frame both ways (a silent bus);
                              without +D the next frame
  flood:COB:RATE_HZ@T+D       send frames COB (DLC 8, a sequence number in
                              bytes 0..3) at RATE_HZ (up to 100000) on the
                              PLC side. vcan has no arbitration: to emulate a
                              saturated 1 Mbit/s bus that the flood wins,
                              no frame that would lose arbitration to COB (a
                              higher identifier) is forwarded, either way,
                              during the flood; those frames are lost
  error-frame:CLASS@T[+D]     send CAN error frames (can_id = CAN_ERR_FLAG |
                              class bits, DLC 8, data zero) on the PLC side:
                              once at T, or every 1 ms in the window. CLASS:
                              txtimeout, lostarb, ctrl, prot, trx, ack,
                              busoff, buserror, restarted, or bits 0x001..
                              0x1FF in hex. They reach the sockets of the PLC
                              side that have an error mask (hal's SocketCAN
                              port does: busoff makes it refuse to send until
                              a restarted error frame)
  Encoder faults: both frames of the pair of axis J (1..6; COB-IDs 0x103 +
  2(J-1) and + 1) are re-encoded with can_protocol's encoder, with valid
  inversion, counter and CRC, so that only the content is wrong (a faulty
  encoder on a healthy bus); the two halves of a pair are always treated
  alike; without +D one pair:
  enc-freeze:J@T[+D]          position held at its value at T (the last
                              received before T), velocity passes through
  enc-jump:J:URAD@T[+D]       position offset by URAD micro-radians; without
                              +D from T to the end
  enc-velocity:J:MRAD_S@T[+D] velocity offset by MRAD_S milli-radians/s
  enc-range:J[:URAD]@T[+D]    position set to URAD (default 7000000 = 7 rad,
                              beyond any revolute joint's +-360 deg)

Order per frame: flood, drop, silence, silence-all, then the random draw;
then content faults in command-line order (enc-*, flip, readdress); then
duplicate, replay, forge-stale after the frame; reorder holds the frame and
what follows it, delays add up.

Log (JSON lines, flushed line by line): a "start" record (fault "start")
with the arguments, the origin and the interfaces; one line per injection
event, not per frame:
  {"t_mono_us":..,"t_real_us":..,"fault":"drop","cob_id":"0x103",
   "detail":"...","frames":N,"spec":"drop:0x103@2+1","to":"plc",
   "t_last_mono_us":..,"t_last_real_us":..}
t_mono_us is CLOCK_MONOTONIC of the event or of its first frame (the
injector's own time base), t_real_us the same instant in CLOCK_REALTIME (as
candump -l stamps frames); a window is logged when it closes, with the
frames it affected; a random injection has spec "random". A final "stop"
record has the counters (forwarded per direction, dropped, withheld by a
flood, delayed, reordered, modified, injected, send failures).
)";
  return text.c_str();
}

}  // namespace inject
