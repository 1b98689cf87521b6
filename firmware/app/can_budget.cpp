/**
 * @file can_budget.cpp
 * @brief `can-budget --config FILE [--bitrate BPS]`: the bus budget of a cell.
 *
 * Every frame of one cycle on the field bus and on the internal link, with
 * its worst-case length (Davis et al. 2007,
 * stuffing included), the bus load per cycle at 1 Mbit/s and 500 kbit/s, and
 * each frame's worst-case response time (period and deadline = the cycle,
 * priority by identifier). Exit status 0 when, at the judged bit rate
 * (--bitrate, default the ICD's nominal 1 Mbit/s), every deadline is met and
 * the load is at most 100 %; 1 otherwise; 2 for a refused file or bad usage.
 */
#include <cerrno>
#include <cstdio>
#include <cstring>

#include "firmware/app/cli.hpp"
#include "firmware/config/config_loader.hpp"
#include "firmware/tools/bus_timing.hpp"

namespace {

constexpr std::uint32_t kNominalBps = 1000000U;
constexpr std::uint32_t kSlowBps = 500000U;

constexpr const char* kUsage =
    "Usage: can-budget --config FILE [--bitrate BPS]\n"
    "The bus budget of a cell: every frame of one cycle on the field bus and on\n"
    "the internal link with its worst-case length (stuffing included), the bus\n"
    "load per cycle at 1 Mbit/s and 500 kbit/s, and each frame's worst-case\n"
    "response time (period and deadline = the cycle, priority by identifier).\n"
    "\n"
    "Options:\n"
    "  --config FILE    the cell file (TOML, docs/CONFIG.md)\n"
    "  --bitrate BPS    the bit rate the verdict is judged at, in bit/s: at most\n"
    "                   1000000 and a divisor of 1e9 (default 1000000, the ICD's)\n"
    "  -h, --help       print this text and exit\n"
    "\n"
    "Exit status: 0 when, at the judged bit rate, every deadline is met and the\n"
    "load is at most 100 %; 1 otherwise; 2 for a bad command line, a refused\n"
    "file or a report that could not be written.\n";

enum : int { kOptConfig = plc::cli::kLongOnly, kOptBitrate };

constexpr option kOptions[] = {
    {"config", required_argument, nullptr, kOptConfig},
    {"bitrate", required_argument, nullptr, kOptBitrate},
    {"help", no_argument, nullptr, 'h'},
    {nullptr, 0, nullptr, 0},
};

constexpr plc::cli::Program kProgram{"can-budget", kUsage, "-:h", kOptions};

struct Options {
  const char* config{nullptr};
  std::uint32_t judged_bps{kNominalBps};
};

/// One option of the command line (plc::cli::parse's handler).
int on_option(Options& o, int c, const char* arg) {
  unsigned long v = 0U;
  switch (c) {
    case kOptConfig:
      o.config = arg;
      return plc::cli::kProceed;
    case kOptBitrate:
      if (!plc::cli::parse_unsigned(arg, 1U, kNominalBps, v) || 1000000000UL % v != 0U) {
        return plc::cli::bad_value(kProgram, "--bitrate", arg,
                                   "must divide 1e9 and be at most 1000000");
      }
      o.judged_bps = static_cast<std::uint32_t>(v);
      return plc::cli::kProceed;
    default:
      return plc::cli::unexpected(kProgram, arg);
  }
}

/// @return plc::cli::kProceed, or the exit status (usage printed).
int parse(int argc, char** argv, Options& o) {
  const int status = plc::cli::parse(kProgram, argc, argv,
                                     [&o](int c, const char* arg) { return on_option(o, c, arg); });
  if (status == plc::cli::kProceed && o.config == nullptr) {
    return plc::cli::bad_usage(kProgram, "--config FILE is required");
  }
  return status;
}

struct Verdict {
  bool deadlines_met{true};
  double load{0.0};
};

/// Response times of @p n messages at @p bps; their load and whether all meet their deadline.
template <std::size_t N>
Verdict analyse(const canp::BusMessage (&msgs)[N], std::uint32_t bps, canp::ResponseTime (&rt)[N]) {
  Verdict v;
  if (!canp::analyse_response_times(msgs, N, bps, rt)) {
    v.deadlines_met = false;
    return v;
  }
  for (std::size_t i = 0U; i < N; ++i) {
    v.deadlines_met = v.deadlines_met && rt[i].meets(msgs[i].deadline_us);
  }
  v.load = canp::bus_load(msgs, N, bps);
  return v;
}

/// Print one bus: its frames, bits per cycle and loads; @return its verdict at @p judged_bps.
template <std::size_t N>
bool report_bus(const char* title, const char* iface, const canp::BusMessage (&msgs)[N],
                std::uint32_t period_us, std::uint32_t judged_bps) {
  canp::ResponseTime fast[N];
  canp::ResponseTime slow[N];
  canp::ResponseTime judged[N];
  const Verdict v_fast = analyse(msgs, kNominalBps, fast);
  const Verdict v_slow = analyse(msgs, kSlowBps, slow);
  const Verdict v_judged = analyse(msgs, judged_bps, judged);
  (void)std::printf("\n%s (%s)\n", title, iface);
  (void)std::printf("%-6s %-26s %3s %5s %12s %12s\n", "id", "frame", "dlc", "bits", "R@1M [us]",
                    "R@500k [us]");
  std::uint32_t bits = 0U;
  for (std::size_t i = 0U; i < N; ++i) {
    const std::uint32_t b = canp::worst_case_frame_bits(msgs[i].dlc, msgs[i].extended);
    bits += b;
    (void)std::printf("0x%03X  %-26s %3u %5u %12.1f %12.1f%s\n", msgs[i].id, msgs[i].name,
                      msgs[i].dlc, b, static_cast<double>(fast[i].worst_ns) / 1000.0,
                      static_cast<double>(slow[i].worst_ns) / 1000.0,
                      judged[i].meets(msgs[i].deadline_us) ? "" : "  DEADLINE MISSED");
  }
  (void)std::printf("bits per cycle: %u\n", bits);
  (void)std::printf("load at 1 Mbit/s: %.1f %% (%.3f ms of %.3f ms)%s\n", v_fast.load * 100.0,
                    bits / 1000.0, period_us / 1000.0,
                    v_fast.deadlines_met ? "" : ", deadline missed");
  (void)std::printf("load at 500 kbit/s: %.1f %% (%.3f ms of %.3f ms)%s\n", v_slow.load * 100.0,
                    bits / 500.0, period_us / 1000.0,
                    v_slow.deadlines_met ? "" : ", deadline missed");
  return v_judged.deadlines_met && v_judged.load <= 1.0;
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  const int parsed = parse(argc, argv, opt);
  if (parsed != plc::cli::kProceed) {
    return parsed;
  }
  const char* config = opt.config;
  const std::uint32_t judged_bps = opt.judged_bps;
  const hal::Expected<plc::CellConfig, plc::LoadError> loaded =
      plc::cli::load_cell(kProgram, config);
  if (!loaded) {
    return 2;
  }
  const plc::CellConfig& cell = loaded.value();
  const std::uint32_t period_us = cell.cycle.period_us;
  canp::BusMessage field_msgs[canp::kFieldBusMessages];
  canp::field_bus_messages(period_us, field_msgs);
  canp::BusMessage link_msgs[canp::kLinkBusMessages];
  canp::link_bus_messages(period_us, link_msgs);

  (void)std::printf("# can-budget: %s, cycle %u us, deadline = cycle\n", config, period_us);
  const bool field_ok =
      report_bus("field bus", cell.bus.field.data(), field_msgs, period_us, judged_bps);
  const bool link_ok =
      report_bus("internal link", cell.bus.link.data(), link_msgs, period_us, judged_bps);
  const bool ok = field_ok && link_ok;
  (void)std::printf("\nverdict at %u bit/s: %s\n", judged_bps,
                    ok ? "every deadline met, load within 100 % on both buses" : "NOT SCHEDULABLE");
  if (std::fflush(stdout) != 0) {
    (void)std::fprintf(stderr, "can-budget: cannot write the output: %s\n", std::strerror(errno));
    return 2;
  }
  return ok ? 0 : 1;
}
