/**
 * @file e2e_reaction.cpp
 * @brief End-to-end reaction of the two PLC processes on
 * SocketCAN (vcan), from the kernel receive timestamp of the last frame of a
 * violating encoder cycle to that of the STO pair that turns torque off.
 *
 *   e2e_reaction --config CELL [--iface vcan0] [--trips N] [--csv FILE]
 *                [--summary FILE] [--rt-priority P] [--velocity-deg-s V]
 *                [--joint J] [--rest-cycles N] [--reset-cycles N]
 *                [--confirm-cycles N] [--rearm-timeout-cycles N]
 *                [--decide-timeout-cycles N] [--max-failures N] [--floor]
 *
 * One process plays the six drives and the handle on the field bus (frames
 * per can_protocol/ICD.md, built by can_protocol's encoders), one cycle per
 * period of the cell on absolute deadlines (clock_nanosleep TIMER_ABSTIME on
 * CLOCK_MONOTONIC; SCHED_FIFO --rt-priority when permitted). Each cycle it
 * sends, in this order and in one sendmmsg(2): the handle pair (0x10F,
 * 0x110), then the encoder pairs of axes 1..6 (0x103, 0x104, ..., 0x10D,
 * 0x10E), all with the same counter. A second raw socket on the same
 * interface (the observer: SO_TIMESTAMPNS, SO_RXQ_OVFL) receives every frame
 * the producer sent and the STO halves of both channels (0x101 from A, 0x102
 * from B), each with its kernel receive timestamp.
 *
 * Per trip:
 *   re-arm   enabling device middle, e-stop healthy, every joint at rest; the
 *            reset button pressed for --reset-cycles cycles (a rising edge),
 *            then released; wait for --confirm-cycles consecutive valid STO
 *            pairs 0xA5 / state 0 deciding on cycles from the reset on; after
 *            --rearm-timeout-cycles without them the re-arm counts as failed
 *            and is tried again (a release, a new rising edge);
 *   violate  one cycle in which joint J reports velocity +-V and its position
 *            advanced by V*T (position difference and drive velocity agree,
 *            the input stage's plausibility passes; the one-cycle
 *            acceleration V/T, 1000 deg/s^2 at 20 deg/s and T = 20 ms, is far
 *            above the cell's derived bound); the next cycles at rest at the
 *            new position; the sign alternates from trip to trip. At start
 *            the tool derives channel A's limits for the cell
 *            (plc::channel_a_limits) and refuses to run (exit 2) unless
 *            V < qdot_ub of joint J, V*T <= 1.5 qdot_max T (the input stage's
 *            step limit) and V/T > qddot_ub: only the acceleration check
 *            may trip;
 *   measure  t0 = observer timestamp of the last frame of the violating
 *            cycle k (0x10E, the inverted encoder frame of axis 6), t1 = the
 *            later half of the first valid STO pair (both DLC 4, halves at
 *            most SRVT apart, bytes inverted, CRC right, state <= 3: what a
 *            drive accepts) with byte 0 != 0xA5 (torque off; the PLC sends
 *            0x00, trips with another value are counted) deciding on counter
 *            k or later. reaction = t1 - t0; also t(0x101) - t0 and
 *            t(0x102) - t0. A decision on a later counter is a late decision;
 *            a torque-off pair deciding on a cycle between the re-arm and the
 *            violation voids the trip (a failed re-arm: tried again); no
 *            torque-off pair within --decide-timeout-cycles is a missed trip
 *            (reported; tried again). Voided and tried again as well: a trip
 *            whose cycle k or k - 1 the producer woke for more than T/2 late
 *            (the PLC's watchdog may have decided that counter incomplete:
 *            "voided: late producer"), and one where either STO half is
 *            at or before t0 ("voided: STO half not after t0"). Voided trips
 *            count against --max-failures like failed re-arms;
 *   rest     --rest-cycles cycles at rest, then the next trip.
 * Writes the per-trip CSV (trip,counter,reaction_us,a_us,b_us,deciding_counter)
 * and a summary (also on stdout). Exit status: 0 when all N trips were
 * measured, every decision was on the violating cycle, in state 1, no trip
 * lacked t0, the observer dropped no frame (SO_RXQ_OVFL) and the PLC did not
 * go to FAULT; 1 otherwise; 2 on bad usage, a cell whose limits the
 * violation does not fit, or when the sockets cannot be opened.
 *
 * --floor: the same player (the same cycles, frames and timing, the same
 * trip loop) against build/bench/e2e_echo in place of the PLC: the echo
 * answers every 0x10E at once with one frame 0x7E5 carrying the same bytes
 * (one hop: one receive and one send on the PLC's socket set-up, no
 * computation, no link exchange). The observer also takes 0x7E5 (in both
 * modes, so that the instrument is the same); the inverted counter of byte
 * 6 names the cycle answered. The re-arm is satisfied by --confirm-cycles
 * consecutive answered cycles from the reset on (no STO pairs); t1 = the
 * observer timestamp of the answer carrying cycle k's counter, reaction =
 * t1 - t0; the same voiding rules (late producer, t1 not after t0); no
 * answer within --decide-timeout-cycles is a missed trip. The CSV has the
 * same columns (a_us and b_us: the answer's, as reaction_us; the deciding
 * counter is k) and the summary the same reaction line, so that
 * tests/bench/e2e_reaction.sh reads both runs alike and reports the PLC's
 * reaction as a multiple of this floor, measured in the same guest.
 *
 * A test tool: exceptions and the heap are allowed here (not in the firmware).
 */
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sched.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

#include "can_protocol/crc8.hpp"
#include "can_protocol/icd.hpp"
#include "firmware/adapt/channel_adapters.hpp"
#include "firmware/app/cli.hpp"
#include "firmware/config/config_loader.hpp"

namespace {

constexpr std::uint32_t kStoA = 0x101U;
constexpr std::uint32_t kStoB = 0x102U;
constexpr std::uint32_t kLastFrameId = 0x10EU;  // inverted encoder frame of axis 6
constexpr std::uint32_t kEchoId = 0x7E5U;       // e2e_echo's answer to kLastFrameId
constexpr std::size_t kFramesPerCycle = 14U;
constexpr std::size_t kRing = 1024U;   // cycles remembered
constexpr std::int64_t kMaxAge = 128;  // a counter maps to a cycle at most this old
constexpr double kPi = 3.14159265358979323846;

struct Options {
  std::string config;
  std::string iface{"vcan0"};
  std::string csv;
  std::string summary;
  long trips{1000};
  int rt_priority{90};
  double velocity_deg_s{20.0};
  long joint{1};
  long rest_cycles{2};
  long reset_cycles{3};
  long confirm_cycles{2};
  long rearm_timeout_cycles{25};
  long decide_timeout_cycles{10};
  long max_failures{100};
  bool floor{false};
};

constexpr const char* kUsage =
    "Usage: e2e_reaction --config CELL [--iface IF] [--trips N] [--csv FILE]\n"
    "                    [--summary FILE] [--rt-priority P] [--velocity-deg-s V]\n"
    "                    [--joint J] [--rest-cycles N] [--reset-cycles N]\n"
    "                    [--confirm-cycles N] [--rearm-timeout-cycles N]\n"
    "                    [--decide-timeout-cycles N] [--max-failures N] [--floor]\n"
    "End-to-end reaction of the two PLC processes on SocketCAN: plays the six\n"
    "drives and the handle, makes joint J violate its acceleration bound once\n"
    "per trip, and measures from the kernel receive time of the violating\n"
    "cycle's last frame to that of the STO pair that turns torque off.\n"
    "With --floor, the same against e2e_echo instead of the PLC: to the echo's\n"
    "answer 0x7E5 carrying the violating cycle's counter (one hop, the floor).\n"
    "\n"
    "Options:\n"
    "  --config CELL              the cell the PLC runs (TOML, docs/CONFIG.md)\n"
    "  --iface IF                 the field-bus interface (default vcan0)\n"
    "  --trips N                  trips to measure, 1..1000000 (default 1000)\n"
    "  --csv FILE                 write one row per trip to FILE\n"
    "  --summary FILE             write the summary to FILE too\n"
    "  --rt-priority P            SCHED_FIFO P when permitted, 0..99 (0: none;\n"
    "                             default 90)\n"
    "  --velocity-deg-s V         the violating velocity, in (0, 150] deg/s\n"
    "                             (default 20)\n"
    "  --joint J                  the violating joint, 1..6 (default 1)\n"
    "  --rest-cycles N            cycles at rest after a trip, 2..1000 (default 2)\n"
    "  --reset-cycles N           cycles the reset button is held, 1..1000\n"
    "                             (default 3)\n"
    "  --confirm-cycles N         valid torque-on STO pairs that confirm a\n"
    "                             re-arm, 1..1000 (default 2)\n"
    "  --rearm-timeout-cycles N   cycles before a re-arm counts as failed,\n"
    "                             5..100000 (default 25)\n"
    "  --decide-timeout-cycles N  cycles before a trip counts as missed,\n"
    "                             2..100000 (default 10)\n"
    "  --max-failures N           failed re-arms and voided trips before giving\n"
    "                             up, 0..1000000 (default 100)\n"
    "  --floor                    measure the floor: no PLC, build/bench/e2e_echo\n"
    "                             answers each 0x10E with 0x7E5 (same bytes);\n"
    "                             the re-arm waits for --confirm-cycles answered\n"
    "                             cycles, t1 = the answer to the violating cycle\n"
    "  -h, --help                 print this text and exit\n"
    "\n"
    "Exit status: 0 when all N trips were measured, every decision was on the\n"
    "violating cycle, in state 1, no trip lacked t0, the observer dropped no\n"
    "frame and the PLC did not go to FAULT (--floor: all N trips answered, no\n"
    "trip lacked t0, no frame dropped); 1 otherwise; 2 for a bad command\n"
    "line, a cell whose limits the violation does not fit, or sockets that\n"
    "cannot be opened.\n";

enum : int {
  kOptConfig = plc::cli::kLongOnly,
  kOptIface,
  kOptCsv,
  kOptSummary,
  kOptTrips,
  kOptRtPriority,
  kOptVelocity,
  kOptJoint,
  kOptRestCycles,
  kOptResetCycles,
  kOptConfirmCycles,
  kOptRearmTimeout,
  kOptDecideTimeout,
  kOptMaxFailures,
  kOptFloor,
};

constexpr option kOptions[] = {
    {"config", required_argument, nullptr, kOptConfig},
    {"iface", required_argument, nullptr, kOptIface},
    {"csv", required_argument, nullptr, kOptCsv},
    {"summary", required_argument, nullptr, kOptSummary},
    {"trips", required_argument, nullptr, kOptTrips},
    {"rt-priority", required_argument, nullptr, kOptRtPriority},
    {"velocity-deg-s", required_argument, nullptr, kOptVelocity},
    {"joint", required_argument, nullptr, kOptJoint},
    {"rest-cycles", required_argument, nullptr, kOptRestCycles},
    {"reset-cycles", required_argument, nullptr, kOptResetCycles},
    {"confirm-cycles", required_argument, nullptr, kOptConfirmCycles},
    {"rearm-timeout-cycles", required_argument, nullptr, kOptRearmTimeout},
    {"decide-timeout-cycles", required_argument, nullptr, kOptDecideTimeout},
    {"max-failures", required_argument, nullptr, kOptMaxFailures},
    {"floor", no_argument, nullptr, kOptFloor},
    {"help", no_argument, nullptr, 'h'},
    {nullptr, 0, nullptr, 0},
};

constexpr plc::cli::Program kProgram{"e2e_reaction", kUsage, "-:h", kOptions};

/// An integer option's range and where it goes.
struct IntOption {
  int id;
  long lo;
  long hi;
  long Options::*field;
};

constexpr IntOption kIntOptions[] = {
    {kOptTrips, 1, 1000000, &Options::trips},
    {kOptJoint, 1, 6, &Options::joint},
    {kOptRestCycles, 2, 1000, &Options::rest_cycles},
    {kOptResetCycles, 1, 1000, &Options::reset_cycles},
    {kOptConfirmCycles, 1, 1000, &Options::confirm_cycles},
    {kOptRearmTimeout, 5, 100000, &Options::rearm_timeout_cycles},
    {kOptDecideTimeout, 2, 100000, &Options::decide_timeout_cycles},
    {kOptMaxFailures, 0, 1000000, &Options::max_failures},
};

/// The option's name as written in the table (for messages).
std::string option_name(int id) {
  const option* o = plc::cli::option_by_value(kOptions, id);
  return std::string("--") + (o != nullptr ? o->name : "?");
}

/// A decimal integer in [lo, hi] (0 <= lo) into @p out; false with the reason and the usage
/// printed.
bool to_long(int id, const char* value, long lo, long hi, long& out) {
  unsigned long v = 0U;
  if (!plc::cli::parse_unsigned(value, static_cast<unsigned long>(lo),
                                static_cast<unsigned long>(hi), v)) {
    const std::string range =
        "is not an integer in " + std::to_string(lo) + ".." + std::to_string(hi);
    (void)plc::cli::bad_value(kProgram, option_name(id).c_str(), value, range.c_str());
    return false;
  }
  out = static_cast<long>(v);
  return true;
}

/// One option of the command line (plc::cli::parse's handler).
int on_option(Options& o, int c, const char* value) {
  for (const IntOption& i : kIntOptions) {
    if (i.id == c) {
      return to_long(c, value, i.lo, i.hi, o.*i.field) ? plc::cli::kProceed : plc::cli::kExitUsage;
    }
  }
  long priority = 0;
  char* end = nullptr;
  switch (c) {
    case kOptConfig:
      o.config = value;
      return plc::cli::kProceed;
    case kOptIface:
      o.iface = value;
      return plc::cli::kProceed;
    case kOptCsv:
      o.csv = value;
      return plc::cli::kProceed;
    case kOptSummary:
      o.summary = value;
      return plc::cli::kProceed;
    case kOptFloor:
      o.floor = true;
      return plc::cli::kProceed;
    case kOptRtPriority:
      if (!to_long(c, value, 0, 99, priority)) {
        return plc::cli::kExitUsage;
      }
      o.rt_priority = static_cast<int>(priority);
      return plc::cli::kProceed;
    case kOptVelocity:
      o.velocity_deg_s = std::strtod(value, &end);
      if (end == value || *end != '\0' || !(o.velocity_deg_s > 0.0) || o.velocity_deg_s > 150.0) {
        return plc::cli::bad_value(kProgram, "--velocity-deg-s", value,
                                   "is not a number in (0, 150]");
      }
      return plc::cli::kProceed;
    default:
      return plc::cli::unexpected(kProgram, value);
  }
}

/// @return plc::cli::kProceed, or the exit status (usage printed).
int parse(int argc, char** argv, Options& o) {
  const int status = plc::cli::parse(
      kProgram, argc, argv, [&o](int c, const char* value) { return on_option(o, c, value); });
  if (status == plc::cli::kProceed && o.config.empty()) {
    return plc::cli::bad_usage(kProgram, "--config CELL is required");
  }
  return status;
}

std::int64_t mono_ns() {
  timespec ts{};
  (void)clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

timespec to_timespec(std::int64_t ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1000000000LL);
  ts.tv_nsec = static_cast<long>(ns % 1000000000LL);
  return ts;
}

/// A raw CAN socket bound to @p iface (throws on failure).
int open_raw(const std::string& iface) {
  const int s = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (s < 0) {
    throw std::runtime_error(std::string("socket(PF_CAN): ") + std::strerror(errno));
  }
  if (iface.size() >= IFNAMSIZ) {
    throw std::runtime_error("interface name too long: " + iface);
  }
  ifreq ifr{};
  std::memcpy(ifr.ifr_name, iface.c_str(), iface.size() + 1U);
  if (::ioctl(s, SIOCGIFINDEX, &ifr) != 0) {
    throw std::runtime_error("no interface " + iface + ": " + std::strerror(errno));
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifr.ifr_ifindex;
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-reinterpret-cast): the socket API
  if (::bind(s, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    throw std::runtime_error("bind " + iface + ": " + std::strerror(errno));
  }
  return s;
}

/// One STO half as the observer saw it.
struct Half {
  bool have{false};
  std::int64_t t_ns{0};  ///< kernel receive time, CLOCK_REALTIME
  std::uint8_t len{0U};
  std::array<std::uint8_t, 8> data{};
};

/// What the producer sent in one cycle and what came back for it.
struct Cycle {
  std::int64_t index{-1};
  std::uint8_t counter{0U};
  std::int64_t t_last_ns{0};     ///< observer time of 0x10E of this cycle (0: not seen)
  std::int64_t wake_late_ns{0};  ///< how late the producer woke for this cycle
  int frames_seen{0};
  std::int64_t t_echo_ns{0};  ///< observer time of e2e_echo's answer to this cycle (0: none)
  Half a;                     ///< 0x101 deciding on this cycle
  Half b;                     ///< 0x102 deciding on this cycle
};

/// A decided STO pair of one cycle.
struct Pair {
  bool valid{false};
  bool srvt_apart{false};  ///< rejected only because its halves are more than SRVT apart
  std::uint8_t command{0U};
  std::uint8_t state{0U};
  std::int64_t t_a_ns{0};
  std::int64_t t_b_ns{0};
};

/// The STO pair of @p c as a drive judges it (ICD, SRDO rules 1-4 and the
/// PLC state range): halves at most @p srvt_ns apart (exactly SRVT still
/// passes), DLC 4, inverted, CRC right, state <= 3.
Pair pair_of(const Cycle& c, std::int64_t srvt_ns) {
  Pair p;
  if (!c.a.have || !c.b.have || c.a.len != canp::kStoDlc || c.b.len != canp::kStoDlc) {
    return p;
  }
  for (std::size_t i = 0U; i < canp::kStoDlc; ++i) {
    if (c.b.data[i] != static_cast<std::uint8_t>(~c.a.data[i])) {
      return p;
    }
  }
  if (canp::icd_crc(canp::kStoCobId, c.a.data.data(), 3U) != c.a.data[3] ||
      c.a.data[1] > canp::state_byte(canp::PlcState::kStartup)) {
    return p;
  }
  if (std::llabs(c.a.t_ns - c.b.t_ns) > srvt_ns) {
    p.srvt_apart = true;  // a drive rejects it: no pair for this cycle
    return p;
  }
  p.valid = true;
  p.command = c.a.data[0];
  p.state = c.a.data[1];
  p.t_a_ns = c.a.t_ns;
  p.t_b_ns = c.b.t_ns;
  return p;
}

/// The one-cycle violation as sent, against channel A's limits for the cell.
struct Violation {
  std::int16_t velocity_mrad_s{0};  ///< drive velocity of the violating cycle (magnitude)
  std::int64_t step_urad{0};        ///< position advance in that cycle (magnitude)
  double v_rad_s{0.0};              ///< V: the drive's velocity as sent
  double qd_rad_s{0.0};             ///< the position difference over T, as the PLC derives it
  double step_rad{0.0};             ///< V*T as sent
  double step_max_rad{0.0};         ///< the input stage's step limit 1.5 qdot_max T
  double acc_rad_s2{0.0};           ///< V/T: the one-cycle acceleration from rest
  double qdot_ub_rad_s{0.0};        ///< channel A's joint velocity bound
  double qddot_ub_rad_s2{0.0};      ///< channel A's joint acceleration bound
};

/// Producer and observer on one interface.
class Bench {
 public:
  explicit Bench(const Options& o) : opt_{o} {
    tx_ = open_raw(o.iface);
    // The producer receives nothing.
    if (::setsockopt(tx_, SOL_CAN_RAW, CAN_RAW_FILTER, nullptr, 0) != 0) {
      throw std::runtime_error(std::string("CAN_RAW_FILTER: ") + std::strerror(errno));
    }
    rx_ = open_raw(o.iface);
    // 0x100..0x11F and the echo's answer, data frames only.
    const std::array<can_filter, 2> f{can_filter{0x100U, CAN_EFF_FLAG | CAN_RTR_FLAG | 0x7E0U},
                                      can_filter{kEchoId, CAN_EFF_FLAG | CAN_RTR_FLAG | 0x7FFU}};
    const int on = 1;
    const int buf = 4 * 1024 * 1024;
    if (::setsockopt(rx_, SOL_CAN_RAW, CAN_RAW_FILTER, f.data(), sizeof f) != 0 ||
        ::setsockopt(rx_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) != 0 ||
        ::setsockopt(rx_, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on) != 0) {
      throw std::runtime_error(std::string("observer socket options: ") + std::strerror(errno));
    }
    if (::setsockopt(rx_, SOL_SOCKET, SO_RCVBUFFORCE, &buf, sizeof buf) != 0) {
      (void)::setsockopt(rx_, SOL_SOCKET, SO_RCVBUF, &buf, sizeof buf);
    }
    ring_.resize(kRing);
    last_cycle_of_counter_.fill(-1);
  }
  Bench(const Bench&) = delete;
  Bench& operator=(const Bench&) = delete;
  Bench(Bench&&) = delete;
  Bench& operator=(Bench&&) = delete;
  ~Bench() {
    (void)::close(tx_);
    (void)::close(rx_);
  }

  void set_cycle(std::uint32_t period_us, std::uint32_t srvt_us, std::uint32_t sct_us) {
    period_us_ = period_us;
    srvt_us_ = srvt_us;
    sct_us_ = sct_us;
  }
  void set_violation(const Violation& v) { vio_ = v; }
  int run();

 private:
  enum class Phase { kWarmup, kReset, kWaitArm, kWaitTrip, kRest };

  Cycle& at(std::int64_t index) { return ring_[static_cast<std::size_t>(index) % kRing]; }
  /// The cycle a counter names (the latest sent with it), or -1.
  std::int64_t cycle_of(std::uint8_t counter, std::int64_t now) const {
    const std::int64_t c = last_cycle_of_counter_[counter];
    return (c >= 0 && c >= now - kMaxAge) ? c : -1;
  }
  void drain(std::int64_t now_cycle);
  void send_cycle(std::int64_t n, bool reset, bool violate, std::int64_t late_ns);
  /// Is cycle @p c decided (both halves in; --floor: answered) or given up (too old)?
  bool settled(std::int64_t c, std::int64_t n) {
    const Cycle& cy = at(c);
    const bool decided = opt_.floor ? cy.t_echo_ns != 0 : (cy.a.have && cy.b.have);
    return decided || n - c > 4;
  }
  /// --floor: the violating cycle's answer, once it is in. @return the trip is done
  bool floor_trip(std::int64_t period_ns);
  void begin_reset(std::int64_t n);
  /// Did the producer wake more than T/2 late for the violating cycle @p v
  /// or the one @p before it?
  static bool producer_late(const Cycle& v, const Cycle& before, std::int64_t period_ns) {
    return v.wake_late_ns > period_ns / 2 || before.wake_late_ns > period_ns / 2;
  }
  void write_summary(double wall_s);

  const Options& opt_;
  std::uint32_t period_us_{4000U};
  std::uint32_t srvt_us_{2000U};
  std::uint32_t sct_us_{10000U};
  Violation vio_;
  int tx_{-1};
  int rx_{-1};
  std::vector<Cycle> ring_;
  std::array<std::int64_t, 256> last_cycle_of_counter_{};

  // Joint state (urad) and the violation.
  std::int32_t q_urad_{0};
  int sign_{1};

  // Results.
  struct Trip {
    long trip;
    unsigned counter;
    double reaction_us;
    double a_us;
    double b_us;
    unsigned deciding;
    std::int64_t late_cycles;
    unsigned state;
  };
  std::vector<Trip> trips_;
  long rearm_timeouts_{0};
  long pre_trips_{0};
  long missed_{0};
  long no_t0_{0};
  long late_{0};
  long srvt_apart_{0};
  long not_tripped_state_{0};
  long off_not_zero_{0};  ///< measured trips whose torque-off byte 0 was not 0x00
  long voided_late_{0};   ///< voided: the producer woke > T/2 late for cycle k or k - 1
  long voided_t0_{0};     ///< voided: an STO half at or before t0
  long attempts_{0};
  bool fault_{false};
  std::uint32_t observer_drops_{0U};
  long observer_incomplete_{0};
  std::int64_t cycles_sent_{0};
  long late_wakeups_{0};
  long skipped_slots_{0};
  std::int64_t max_late_ns_{0};
  std::string rt_note_;

  // State machine.
  Phase phase_{Phase::kWarmup};
  std::int64_t phase_start_{0};
  std::int64_t scan_{0};  ///< next cycle to look at
  long consecutive_{0};
  std::int64_t violating_{-1};
};

// The observer reads its socket itself rather than through hal's
// SocketCanPort: the instrument must not share the receive path it measures
// (the PLC's), and it needs batches (recvmmsg) and the kernel's drop count
// (SO_RXQ_OVFL), which hal does not offer.
void Bench::drain(std::int64_t now_cycle) {
  constexpr unsigned kBatch = 64U;
  std::array<can_frame, kBatch> frames{};
  std::array<iovec, kBatch> iov{};
  std::array<std::array<char, CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t))>,
             kBatch>
      control{};
  std::array<mmsghdr, kBatch> msgs{};
  for (;;) {
    for (unsigned i = 0U; i < kBatch; ++i) {
      iov[i] = iovec{&frames[i], sizeof(can_frame)};
      msgs[i] = mmsghdr{};
      msgs[i].msg_hdr.msg_iov = &iov[i];
      msgs[i].msg_hdr.msg_iovlen = 1U;
      msgs[i].msg_hdr.msg_control = control[i].data();
      msgs[i].msg_hdr.msg_controllen = control[i].size();
    }
    const int got = ::recvmmsg(rx_, msgs.data(), kBatch, MSG_DONTWAIT, nullptr);
    if (got < 0) {
      if (errno == EAGAIN || errno == EINTR) {
        return;
      }
      throw std::runtime_error(std::string("recvmmsg: ") + std::strerror(errno));
    }
    for (unsigned i = 0U; i < static_cast<unsigned>(got); ++i) {
      std::int64_t t_ns = 0;
      msghdr& m = msgs[i].msg_hdr;
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wold-style-cast"
#pragma GCC diagnostic ignored "-Wsign-conversion"
#pragma GCC diagnostic ignored "-Wcast-align"
      // CMSG_* are the kernel's macros; they cast internally.
      for (cmsghdr* c = CMSG_FIRSTHDR(&m); c != nullptr; c = CMSG_NXTHDR(&m, c)) {
        if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
          timespec ts{};
          std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
          t_ns = static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
        } else if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL) {
          std::uint32_t drops = 0U;
          std::memcpy(&drops, CMSG_DATA(c), sizeof drops);
          observer_drops_ = drops;
        }
      }
#pragma GCC diagnostic pop
      if (t_ns == 0) {
        throw std::runtime_error("a frame without a kernel receive timestamp");
      }
      const can_frame& f = frames[i];
      const std::uint32_t id = f.can_id & CAN_SFF_MASK;
      if (id == kEchoId) {
        if (f.len <= 6U) {
          continue;
        }
        // The echo copied 0x10E's bytes: the counter is byte 6, inverted.
        const std::int64_t c = cycle_of(static_cast<std::uint8_t>(~f.data[6]), now_cycle);
        if (c >= 0 && at(c).t_echo_ns == 0) {
          at(c).t_echo_ns = t_ns;  // the first answer counts
        }
      } else if (id == kStoA || id == kStoB) {
        if (f.len < 3U) {
          continue;  // no counter: cannot be attributed (and is no valid half)
        }
        const auto ctr = static_cast<std::uint8_t>(id == kStoA ? f.data[2] : ~f.data[2]);
        const std::int64_t c = cycle_of(ctr, now_cycle);
        if (c < 0) {
          continue;  // a counter not sent recently (start-up, watchdog ahead)
        }
        Half& h = id == kStoA ? at(c).a : at(c).b;
        if (h.have) {
          continue;  // the first half for a counter counts
        }
        h.have = true;
        h.t_ns = t_ns;
        h.len = f.len;
        std::memcpy(h.data.data(), f.data, std::min<std::size_t>(f.len, 8U));
      } else if (id >= canp::kHandleCobId - 12U && id <= canp::kHandleCobId + 1U) {
        // One of our own frames: its counter is byte 6 (encoder) or 2 (handle),
        // inverted in the inverted frames (even COB-IDs).
        const std::size_t pos = id >= canp::kHandleCobId ? 2U : 6U;
        if (f.len <= pos) {
          continue;
        }
        const bool inverted = (id % 2U) == 0U;
        const auto ctr = static_cast<std::uint8_t>(inverted ? ~f.data[pos] : f.data[pos]);
        const std::int64_t c = cycle_of(ctr, now_cycle);
        if (c < 0) {
          continue;
        }
        Cycle& cy = at(c);
        ++cy.frames_seen;
        if (id == kLastFrameId) {
          cy.t_last_ns = t_ns;
        }
      }
    }
    if (static_cast<unsigned>(got) < kBatch) {
      return;
    }
  }
}

void Bench::send_cycle(std::int64_t n, bool reset, bool violate, std::int64_t late_ns) {
  const auto counter = static_cast<std::uint8_t>(static_cast<std::uint64_t>(n) & 0xFFU);
  Cycle& cy = at(n);
  cy = Cycle{};
  cy.index = n;
  cy.counter = counter;
  cy.wake_late_ns = late_ns;
  last_cycle_of_counter_[counter] = n;

  std::array<hal::CanFrame, kFramesPerCycle> out{};
  canp::FramePair pair;
  canp::HandleSample h;
  h.enabling = canp::Enabling::kEnabled;
  h.estop_healthy = true;
  h.reset_pressed = reset;
  h.counter = counter;
  canp::encode_handle(h, pair);
  out[0] = pair.normal;
  out[1] = pair.inverted;
  std::int16_t vel = 0;
  if (violate) {
    // Advance by vel * T exactly (vio_.step_urad), so that the position
    // difference over the cycle is the drive's velocity (to the quantum).
    vel = static_cast<std::int16_t>(sign_ * vio_.velocity_mrad_s);
    q_urad_ = static_cast<std::int32_t>(q_urad_ + sign_ * vio_.step_urad);
  }
  for (std::size_t axis = 1U; axis <= canp::kAxisCount; ++axis) {
    canp::EncoderSample s;
    const bool moving = axis == static_cast<std::size_t>(opt_.joint);
    s.position_urad = moving ? q_urad_ : 0;
    s.velocity_mrad_s = moving ? vel : std::int16_t{0};
    s.counter = counter;
    if (!canp::encode_encoder(axis, s, pair)) {
      throw std::logic_error("encode_encoder refused an axis");
    }
    out[2U * axis] = pair.normal;
    out[2U * axis + 1U] = pair.inverted;
  }
  std::array<can_frame, kFramesPerCycle> raw{};
  std::array<iovec, kFramesPerCycle> iov{};
  std::array<mmsghdr, kFramesPerCycle> msgs{};
  for (std::size_t i = 0U; i < kFramesPerCycle; ++i) {
    raw[i].can_id = out[i].id & CAN_SFF_MASK;
    raw[i].len = out[i].len;
    std::memcpy(raw[i].data, out[i].data.data(), out[i].len);
    iov[i] = iovec{&raw[i], sizeof(can_frame)};
    msgs[i].msg_hdr.msg_iov = &iov[i];
    msgs[i].msg_hdr.msg_iovlen = 1U;
  }
  std::size_t done = 0U;
  int tries = 0;
  while (done < kFramesPerCycle) {
    const int r =
        ::sendmmsg(tx_, msgs.data() + done, static_cast<unsigned>(kFramesPerCycle - done), 0);
    if (r > 0) {
      done += static_cast<std::size_t>(r);
      continue;
    }
    if ((errno == EAGAIN || errno == ENOBUFS || errno == EINTR) && ++tries < 100) {
      pollfd p{tx_, POLLOUT, 0};
      (void)::poll(&p, 1U, 1);
      continue;
    }
    throw std::runtime_error(std::string("sendmmsg: ") + std::strerror(errno));
  }
  ++cycles_sent_;
}

void Bench::begin_reset(std::int64_t n) {
  phase_ = Phase::kReset;
  phase_start_ = n;
  scan_ = n;
  consecutive_ = 0;
}

double quantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) {
    return std::nan("");
  }
  // Nearest rank: the smallest value with at least q of the values at or below it.
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(sorted.size())));
  return sorted[std::clamp<std::size_t>(rank, 1U, sorted.size()) - 1U];
}

std::string stats_line(const char* what, std::vector<double> v) {
  std::sort(v.begin(), v.end());
  char line[256];
  if (v.empty()) {
    std::snprintf(line, sizeof line, "%-26s none measured", what);
    return line;
  }
  const double mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  std::snprintf(line, sizeof line, "%-26s p50 %8.0f  p99 %8.0f  max %8.0f  min %8.0f  mean %8.0f",
                what, quantile(v, 0.50), quantile(v, 0.99), v.back(), v.front(), mean);
  return line;
}

void Bench::write_summary(double wall_s) {
  std::vector<double> r;
  std::vector<double> a;
  std::vector<double> b;
  for (const Trip& t : trips_) {
    r.push_back(t.reaction_us);
    a.push_back(t.a_us);
    b.push_back(t.b_us);
  }
  std::vector<std::string> lines;
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "e2e_reaction: %s, T = %u us, SRVT = %u us, SCT = %u us; joint %ld at +-%.1f deg/s "
                "for one cycle (%.0f deg/s^2); handle pair sent first, then encoder pairs 1..6",
                opt_.config.c_str(), period_us_, srvt_us_, sct_us_, opt_.joint, opt_.velocity_deg_s,
                opt_.velocity_deg_s * 1e6 / period_us_);
  lines.emplace_back(buf);
  std::snprintf(buf, sizeof buf,
                "channel A's limits for joint %ld: V = %.4f rad/s (%d mrad/s) < qdot_ub %.4f rad/s "
                "(position difference / T %.4f rad/s); V*T = %.6f rad <= step limit 1.5 qdot_max T "
                "= %.6f rad; V/T = %.2f rad/s^2 > qddot_ub %.2f rad/s^2",
                opt_.joint, vio_.v_rad_s, static_cast<int>(vio_.velocity_mrad_s),
                vio_.qdot_ub_rad_s, vio_.qd_rad_s, vio_.step_rad, vio_.step_max_rad,
                vio_.acc_rad_s2, vio_.qddot_ub_rad_s2);
  lines.emplace_back(buf);
  if (opt_.floor) {
    lines.emplace_back(
        "floor (--floor): no PLC; e2e_echo answers each 0x10E with one 0x7E5 (same bytes); "
        "t0 = kernel rx timestamp (observer socket) of 0x10E of the violating cycle; t1 = that "
        "of the answer carrying its counter; re-arm: --confirm-cycles answered cycles");
  } else {
    lines.emplace_back(
        "t0 = kernel rx timestamp (observer socket) of 0x10E of the violating cycle; t1 = the "
        "later half of the first valid STO pair (halves at most SRVT apart) with byte 0 != 0xA5 "
        "(torque off; the PLC sends 0x00) deciding on that counter or later");
  }
  std::snprintf(buf, sizeof buf,
                "trips measured: %zu of %ld asked (%ld attempts); failed re-arms: %ld (re-arm "
                "timeouts %ld, tripped before the violation %ld); late decisions: %ld; missed "
                "(no torque-off pair in %ld cycles): %ld; t0 not seen: %ld",
                trips_.size(), opt_.trips, attempts_, rearm_timeouts_ + pre_trips_, rearm_timeouts_,
                pre_trips_, late_, opt_.decide_timeout_cycles, missed_, no_t0_);
  lines.emplace_back(buf);
  std::snprintf(buf, sizeof buf,
                "voided and tried again: %ld (voided: late producer (cycle k or k - 1 woke more "
                "than T/2 late) %ld; voided: STO half not after t0 %ld)",
                voided_late_ + voided_t0_, voided_late_, voided_t0_);
  lines.emplace_back(buf);
  lines.push_back(stats_line("reaction t1 - t0 (us):", r));
  if (!opt_.floor) {
    lines.push_back(stats_line("channel A 0x101 - t0 (us):", a));
    lines.push_back(stats_line("channel B 0x102 - t0 (us):", b));
  }
  std::snprintf(buf, sizeof buf,
                "STO pairs rejected for halves more than SRVT apart (a drive rejects them; not "
                "measured): %ld; deciding pairs not in state 1 (tripped): %ld; torque-off byte 0 "
                "not 0x00 (expected 0): %ld%s",
                srvt_apart_, not_tripped_state_, off_not_zero_,
                fault_ ? "; the PLC went to FAULT (state 2)" : "");
  lines.emplace_back(buf);
  std::snprintf(buf, sizeof buf,
                "producer: %lld cycles sent, %ld wake-ups later than T/2 (max %.1f ms late), %ld "
                "cycle slots skipped after a stall; %s",
                static_cast<long long>(cycles_sent_), late_wakeups_,
                static_cast<double>(max_late_ns_) / 1e6, skipped_slots_, rt_note_.c_str());
  lines.emplace_back(buf);
  std::snprintf(buf, sizeof buf,
                "observer: %u frames dropped (SO_RXQ_OVFL), %ld cycles with fewer than 14 own "
                "frames seen; wall time %.1f s",
                observer_drops_, observer_incomplete_, wall_s);
  lines.emplace_back(buf);
  std::FILE* f = opt_.summary.empty() ? nullptr : std::fopen(opt_.summary.c_str(), "w");
  const int open_errno = errno;
  for (const std::string& l : lines) {
    std::printf("%s\n", l.c_str());
    if (f != nullptr) {
      std::fprintf(f, "%s\n", l.c_str());
    }
  }
  std::fflush(stdout);
  if (f != nullptr) {
    std::fclose(f);
  } else if (!opt_.summary.empty()) {
    throw std::runtime_error(opt_.summary + ": " + std::strerror(open_errno));
  }
  if (!opt_.csv.empty()) {
    std::FILE* c = std::fopen(opt_.csv.c_str(), "w");
    if (c == nullptr) {
      throw std::runtime_error(opt_.csv + ": " + std::strerror(errno));
    }
    std::fprintf(c, "trip,counter,reaction_us,a_us,b_us,deciding_counter\n");
    for (const Trip& t : trips_) {
      std::fprintf(c, "%ld,%u,%.3f,%.3f,%.3f,%u\n", t.trip, t.counter, t.reaction_us, t.a_us,
                   t.b_us, t.deciding);
    }
    if (std::fclose(c) != 0) {
      throw std::runtime_error(opt_.csv + ": " + std::strerror(errno));
    }
  }
}

bool Bench::floor_trip(std::int64_t period_ns) {
  const Cycle& v = at(violating_);
  if (v.t_echo_ns == 0) {
    return false;
  }
  const std::int64_t t0 = v.t_last_ns;
  if (producer_late(v, at(violating_ - 1), period_ns)) {
    ++voided_late_;  // as in the PLC mode, so that both count the same trips
  } else if (t0 == 0) {
    ++no_t0_;
  } else if (v.t_echo_ns <= t0) {
    ++voided_t0_;
  } else {
    Trip t{};
    t.trip = static_cast<long>(trips_.size()) + 1;
    t.counter = v.counter;
    t.reaction_us = static_cast<double>(v.t_echo_ns - t0) / 1000.0;
    t.a_us = t.reaction_us;
    t.b_us = t.reaction_us;
    t.deciding = v.counter;
    t.late_cycles = 0;
    t.state = canp::state_byte(canp::PlcState::kTripped);
    trips_.push_back(t);
  }
  return true;
}

int Bench::run() {
  if (opt_.rt_priority > 0) {
    sched_param p{};
    p.sched_priority = opt_.rt_priority;
    if (::sched_setscheduler(0, SCHED_FIFO, &p) == 0) {
      rt_note_ = "SCHED_FIFO " + std::to_string(opt_.rt_priority);
      (void)::mlockall(MCL_CURRENT | MCL_FUTURE);
    } else {
      rt_note_ = std::string("no SCHED_FIFO (") + std::strerror(errno) + ")";
    }
  } else {
    rt_note_ = "normal priority";
  }
  trips_.reserve(static_cast<std::size_t>(opt_.trips));
  const std::int64_t period_ns = static_cast<std::int64_t>(period_us_) * 1000;
  const std::int64_t srvt_ns = static_cast<std::int64_t>(srvt_us_) * 1000;
  const long warmup = 10;
  const std::int64_t max_cycles =
      static_cast<std::int64_t>(opt_.trips) *
          (opt_.rest_cycles + opt_.reset_cycles + opt_.confirm_cycles + 6) * 3 +
      1000;
  const std::int64_t start_mono = mono_ns();
  std::int64_t deadline = start_mono + period_ns;
  std::int64_t n = 0;
  bool stop = false;
  while (!stop && n < max_cycles) {
    const timespec ts = to_timespec(deadline);
    while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
    const std::int64_t late = mono_ns() - deadline;
    max_late_ns_ = std::max(max_late_ns_, late);
    if (late > period_ns / 2) {
      ++late_wakeups_;
    }
    if (late > period_ns) {
      // A stall: the missed slots are skipped, the counters stay contiguous.
      const std::int64_t skip = late / period_ns;
      skipped_slots_ += static_cast<long>(skip);
      deadline += skip * period_ns;
    }
    deadline += period_ns;

    drain(n);
    if (n >= 2 && at(n - 2).index == n - 2 &&
        at(n - 2).frames_seen < static_cast<int>(kFramesPerCycle)) {
      ++observer_incomplete_;
    }

    bool reset = false;
    bool violate = false;
    switch (phase_) {
      case Phase::kWarmup:
        if (n >= warmup) {
          begin_reset(n);
          reset = true;
        }
        break;
      case Phase::kReset:
        if (n - phase_start_ < opt_.reset_cycles) {
          reset = true;
          break;
        }
        phase_ = Phase::kWaitArm;
        [[fallthrough]];
      case Phase::kWaitArm: {
        while (scan_ < n && settled(scan_, n)) {
          if (opt_.floor) {
            consecutive_ = at(scan_).t_echo_ns != 0 ? consecutive_ + 1 : 0;
            ++scan_;
            continue;
          }
          const Pair p = pair_of(at(scan_), srvt_ns);
          srvt_apart_ += p.srvt_apart ? 1 : 0;
          if (p.valid && p.state == canp::state_byte(canp::PlcState::kFault)) {
            fault_ = true;
          }
          consecutive_ = (p.valid && p.command == canp::kTorquePermitted &&
                          p.state == canp::state_byte(canp::PlcState::kRun))
                             ? consecutive_ + 1
                             : 0;
          ++scan_;
        }
        if (fault_) {
          stop = true;
          break;
        }
        if (consecutive_ >= opt_.confirm_cycles) {
          violate = true;
          violating_ = n;
          phase_ = Phase::kWaitTrip;
          ++attempts_;
          // scan_ stays: cycles after the confirmation up to n - 1 must still
          // be torque on (else the trip is void).
        } else if (n - phase_start_ > opt_.rearm_timeout_cycles) {
          ++rearm_timeouts_;
          phase_ = Phase::kRest;  // release the button, then a new rising edge
          phase_start_ = n;
        }
        break;
      }
      case Phase::kWaitTrip: {
        bool done = opt_.floor && floor_trip(period_ns);
        while (!opt_.floor && !done && scan_ < n && settled(scan_, n)) {
          const Cycle& cy = at(scan_);
          const Pair p = pair_of(cy, srvt_ns);
          srvt_apart_ += p.srvt_apart ? 1 : 0;
          if (p.valid && p.state == canp::state_byte(canp::PlcState::kFault)) {
            fault_ = true;
          }
          if (scan_ < violating_) {
            if (!p.valid || p.command != canp::kTorquePermitted) {
              ++pre_trips_;  // torque went off (or no valid pair) before the violation
              done = true;
            }
          } else if (p.valid && p.command != canp::kTorquePermitted) {
            const Cycle& v = at(violating_);
            const Cycle& before = at(violating_ - 1);
            const std::int64_t t0 = v.t_last_ns;
            if (producer_late(v, before, period_ns)) {
              // The PLC's watchdog may have decided counter k (or k - 1) as
              // incomplete: the torque-off is then not the reaction to the
              // violation. Voided, tried again.
              ++voided_late_;
            } else if (t0 == 0) {
              ++no_t0_;
            } else if (p.t_a_ns <= t0 || p.t_b_ns <= t0) {
              ++voided_t0_;  // not a reaction to the violating cycle: voided, tried again
            } else {
              Trip t{};
              t.trip = static_cast<long>(trips_.size()) + 1;
              t.counter = v.counter;
              t.a_us = static_cast<double>(p.t_a_ns - t0) / 1000.0;
              t.b_us = static_cast<double>(p.t_b_ns - t0) / 1000.0;
              t.reaction_us = std::max(t.a_us, t.b_us);
              t.deciding = cy.counter;
              t.late_cycles = scan_ - violating_;
              t.state = p.state;
              if (t.late_cycles != 0) {
                ++late_;
              }
              if (p.state != canp::state_byte(canp::PlcState::kTripped)) {
                ++not_tripped_state_;
              }
              if (p.command != canp::kSafeTorqueOff) {
                ++off_not_zero_;
              }
              trips_.push_back(t);
            }
            done = true;
          }
          ++scan_;
        }
        if (fault_) {
          stop = true;
          break;
        }
        if (!done && n - violating_ > opt_.decide_timeout_cycles) {
          if (producer_late(at(violating_), at(violating_ - 1), period_ns)) {
            ++voided_late_;  // the violation may not have been evaluated as sent
          } else {
            ++missed_;
          }
          done = true;
        }
        if (done) {
          sign_ = -sign_;
          phase_ = Phase::kRest;
          phase_start_ = violating_ + 1;
          if (static_cast<long>(trips_.size()) >= opt_.trips) {
            stop = true;
          } else if (rearm_timeouts_ + pre_trips_ + missed_ + no_t0_ + voided_late_ + voided_t0_ >
                     opt_.max_failures) {
            std::fprintf(stderr, "e2e_reaction: more than %ld failures: giving up\n",
                         opt_.max_failures);
            stop = true;
          }
        }
        break;
      }
      case Phase::kRest:
        if (n - phase_start_ >= opt_.rest_cycles) {
          begin_reset(n);
          reset = true;
        }
        break;
    }
    if (!stop) {
      send_cycle(n, reset, violate, late);
      ++n;
    }
  }
  const double wall_s = static_cast<double>(mono_ns() - start_mono) / 1e9;
  write_summary(wall_s);
  // Voided trips were tried again: they fail the run only through the trip
  // count (the failure limit reached first).
  const bool ok = static_cast<long>(trips_.size()) >= opt_.trips && late_ == 0 && missed_ == 0 &&
                  !fault_ && not_tripped_state_ == 0 && no_t0_ == 0 && observer_drops_ == 0U;
  return ok ? 0 : 1;
}

}  // namespace

namespace {

/// The violation for @p opt on @p cell against channel A's derived limits;
/// false (with a message on stderr) when it would not trip on the joint
/// acceleration alone.
bool check_violation(const Options& opt, const plc::CellConfig& cell, Violation& v) {
  const auto derived = plc::channel_a_limits(cell);
  if (!derived) {
    std::array<char, plc::kRefusalTextCapacity> why{};
    plc::describe(derived.error(), why);
    std::fprintf(stderr, "e2e_reaction: %s refused: %s\n", opt.config.c_str(), why.data());
    return false;
  }
  const plc::ChannelLimits& limits = derived.value();
  const auto k = static_cast<std::size_t>(opt.joint - 1);
  const double period_s = static_cast<double>(cell.cycle.period_us) * 1e-6;
  const long mrad_s = std::lround(opt.velocity_deg_s * kPi / 180.0 * 1000.0);
  v.velocity_mrad_s = static_cast<std::int16_t>(mrad_s);  // <= 2618 at 150 deg/s
  v.step_urad = static_cast<std::int64_t>(v.velocity_mrad_s) * cell.cycle.period_us / 1000;
  v.v_rad_s = static_cast<double>(v.velocity_mrad_s) * 1e-3;
  v.step_rad = static_cast<double>(v.step_urad) * 1e-6;
  v.qd_rad_s = v.step_rad / period_s;
  v.acc_rad_s2 = v.qd_rad_s / period_s;
  v.step_max_rad = 1.5 * cell.robot.qdot_max_rad_s[k] * period_s;
  v.qdot_ub_rad_s = limits.qdot_ub_rad_s[k];
  v.qddot_ub_rad_s2 = limits.qddot_ub_rad_s2[k];
  bool ok = true;
  if (!(v.v_rad_s < v.qdot_ub_rad_s && v.qd_rad_s < v.qdot_ub_rad_s)) {
    std::fprintf(stderr,
                 "e2e_reaction: V = %.4f rad/s (position difference / T %.4f rad/s) is not below "
                 "channel A's qdot_ub %.4f rad/s of joint %ld: the velocity check would trip\n",
                 v.v_rad_s, v.qd_rad_s, v.qdot_ub_rad_s, opt.joint);
    ok = false;
  }
  if (!(v.step_rad <= v.step_max_rad)) {
    std::fprintf(stderr,
                 "e2e_reaction: V*T = %.6f rad exceeds the input stage's step limit 1.5 qdot_max "
                 "T = %.6f rad of joint %ld: the input stage would reject the cycle\n",
                 v.step_rad, v.step_max_rad, opt.joint);
    ok = false;
  }
  if (!(v.acc_rad_s2 > v.qddot_ub_rad_s2)) {
    std::fprintf(stderr,
                 "e2e_reaction: V/T = %.2f rad/s^2 is not above channel A's qddot_ub %.2f "
                 "rad/s^2 of joint %ld: the acceleration check would not trip\n",
                 v.acc_rad_s2, v.qddot_ub_rad_s2, opt.joint);
    ok = false;
  }
  if (!ok) {
    std::fprintf(stderr, "e2e_reaction: %s, T = %u us, %.1f deg/s: refused\n", opt.config.c_str(),
                 cell.cycle.period_us, opt.velocity_deg_s);
  }
  return ok;
}

int run_main(int argc, char** argv) {
  Options opt;
  const int parsed = parse(argc, argv, opt);
  if (parsed != plc::cli::kProceed) {
    return parsed;
  }
  const auto loaded = plc::load_cell_file(opt.config.c_str());
  if (!loaded) {
    std::fprintf(stderr, "e2e_reaction: %s refused: %s\n", opt.config.c_str(),
                 loaded.error().message.data());
    return 2;
  }
  const plc::CellConfig& cell = loaded.value();
  Violation violation;
  if (!check_violation(opt, cell, violation)) {
    return 2;
  }
  Bench bench{opt};
  bench.set_cycle(cell.cycle.period_us, cell.cycle.srvt_us, cell.cycle.sct_us);
  bench.set_violation(violation);
  return bench.run();
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run_main(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "e2e_reaction: %s\n", e.what());
    return 2;
  }
}
