/**
 * @file app_main.cpp
 * @brief `sim --config FILE --scenario FILE [--field IF] [--record LOG]
 * [--record-link LOG] [--csv FILE] [--program FILE] [--fast] [--latency-us N]
 * [--truth]`: the plant
 * simulator.
 *
 * Plays the robot's six drives and the hand-guiding handle for the PLC over
 * the field bus: every cycle the six encoder pairs and the handle pair of the
 * ICD with one counter; obeys the STO pairs like a drive and brakes on torque
 * off. Real time on SocketCAN by default (--field, default the cell's
 * bus.field; the PLC runs as its own processes, scripts/plc-pair; the
 * simulator at SCHED_FIFO 90 (--rt-priority, 0: unchanged) when permitted,
 * above the channels); --fast runs
 * both PLC channels in-process in virtual time instead. --csv writes one row
 * per cycle (runner.hpp), --record a candump log of the field bus,
 * --record-link (--fast) one of the internal link's verdict frames, --program
 * the taught program. --config may be left out when the scenario names its
 * cell. Prints a one-line summary (with --truth, first a line with the
 * simulator's own truth: the first check that failed in its computation and
 * the peak joint ratios); exit 0 when the outcome is the expected one, 1 when
 * it is not, 2 on bad input.
 */
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

#include "firmware/app/cli.hpp"
#include "firmware/config/config_loader.hpp"
#include "sim/runner.hpp"
#include "sim/scenario.hpp"

namespace {

/// Real time: memory locked and SCHED_FIFO @p priority (0: leave the policy).
/// Not permitted: a warning, and the run goes on.
void enter_realtime(int priority) {
  if (priority <= 0) {
    return;
  }
  if (::mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    (void)std::fprintf(stderr, "sim: warning: cannot lock memory (mlockall): %s\n",
                       std::strerror(errno));
  }
  sched_param sp{};
  sp.sched_priority = priority;
  if (::sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
    (void)std::fprintf(stderr, "sim: warning: cannot run at SCHED_FIFO %d: %s\n", priority,
                       std::strerror(errno));
  }
}

/// SCHED_FIFO priority of a real-time run unless --rt-priority says otherwise:
/// above the PLC's channels (80), as the drives and the handle, which have
/// CPUs of their own on a real machine, never wait for the PLC.
constexpr int kDefaultPriority = 90;

constexpr const char* kUsage =
    "Usage: sim [--config FILE] --scenario FILE [--field IF] [--record LOG]\n"
    "           [--record-link LOG] [--csv FILE] [--program FILE] [--fast]\n"
    "           [--latency-us N]\n"
    "           [--rt-priority P] [--truth]\n"
    "The plant simulator: plays the robot's six drives and the hand-guiding\n"
    "handle for the PLC over the field bus, obeys the STO pairs like a drive\n"
    "and brakes on torque off. Real time on SocketCAN by default, the PLC\n"
    "running as its own processes (scripts/plc-pair); --fast runs both PLC\n"
    "channels in-process in virtual time instead. Prints a one-line summary.\n"
    "\n"
    "Options:\n"
    "  --config FILE      the cell file (TOML, docs/CONFIG.md; default: the cell\n"
    "                     the scenario names)\n"
    "  --scenario FILE    the scenario (TOML, sim/scenario.hpp; sim/scenarios/)\n"
    "  --field IF         real time: the field-bus interface (default: the cell's\n"
    "                     bus.field)\n"
    "  --record LOG       write a candump log of the field bus to LOG\n"
    "  --record-link LOG  --fast: write a candump log of the internal link's\n"
    "                     verdict frames (the cell's bus.link) to LOG\n"
    "  --csv FILE         write one row per cycle to FILE (sim/runner.hpp)\n"
    "  --program FILE     write the taught program to FILE (CSV)\n"
    "  --fast             both PLC channels in-process, in virtual time\n"
    "  --latency-us N     --fast: delivery time of every frame on the virtual\n"
    "                     buses, 0..1000000 us (default 100)\n"
    "  --rt-priority P    real time: run at SCHED_FIFO P, 0..99, when permitted\n"
    "                     (0: leave the policy; default 90, above the channels)\n"
    "  --truth            first print the simulator's own truth: the first check\n"
    "                     that failed in its computation and the peak joint ratios\n"
    "  -h, --help         print this text and exit\n"
    "\n"
    "Exit status: 0 when the outcome is the expected one; 1 when it is not; 2 for\n"
    "a bad command line, a refused scenario or cell, or a run that could not be\n"
    "done (a file that cannot be written, an interface that cannot be opened).\n";

enum : int {
  kOptConfig = plc::cli::kLongOnly,
  kOptScenario,
  kOptField,
  kOptRecord,
  kOptRecordLink,
  kOptCsv,
  kOptProgram,
  kOptFast,
  kOptLatency,
  kOptPriority,
  kOptTruth,
};

constexpr option kOptions[] = {
    {"config", required_argument, nullptr, kOptConfig},
    {"scenario", required_argument, nullptr, kOptScenario},
    {"field", required_argument, nullptr, kOptField},
    {"record", required_argument, nullptr, kOptRecord},
    {"record-link", required_argument, nullptr, kOptRecordLink},
    {"csv", required_argument, nullptr, kOptCsv},
    {"program", required_argument, nullptr, kOptProgram},
    {"fast", no_argument, nullptr, kOptFast},
    {"latency-us", required_argument, nullptr, kOptLatency},
    {"rt-priority", required_argument, nullptr, kOptPriority},
    {"truth", no_argument, nullptr, kOptTruth},
    {"help", no_argument, nullptr, 'h'},
    {nullptr, 0, nullptr, 0},
};

constexpr plc::cli::Program kProgram{"sim", kUsage, "-:h", kOptions};

struct Options {
  std::string config;
  std::string scenario_path;
  bool fast{false};
  bool truth{false};
  int rt_priority{kDefaultPriority};
  sim::RunOptions run;
};

/// One option of the command line (plc::cli::parse's handler).
int on_option(Options& o, int c, const char* arg) {
  unsigned long v = 0U;
  switch (c) {
    case kOptConfig:
      o.config = arg;
      break;
    case kOptScenario:
      o.scenario_path = arg;
      break;
    case kOptField:
      o.run.field_if = arg;
      break;
    case kOptRecord:
      o.run.record_path = arg;
      break;
    case kOptRecordLink:
      o.run.record_link_path = arg;
      break;
    case kOptCsv:
      o.run.csv_path = arg;
      break;
    case kOptProgram:
      o.run.program_out = arg;
      break;
    case kOptFast:
      o.fast = true;
      break;
    case kOptTruth:
      o.truth = true;
      break;
    case kOptLatency:
      if (!plc::cli::parse_unsigned(arg, 0U, 1000000U, v)) {
        return plc::cli::bad_value(kProgram, "--latency-us", arg, "is not 0..1000000");
      }
      o.run.latency_us = static_cast<std::uint32_t>(v);
      break;
    case kOptPriority:
      if (!plc::cli::parse_unsigned(arg, 0U, 99U, v)) {
        return plc::cli::bad_value(kProgram, "--rt-priority", arg, "is not 0..99");
      }
      o.rt_priority = static_cast<int>(v);
      break;
    default:
      return plc::cli::unexpected(kProgram, arg);
  }
  return plc::cli::kProceed;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  const int parsed = plc::cli::parse(kProgram, argc, argv,
                                     [&o](int c, const char* arg) { return on_option(o, c, arg); });
  if (parsed != plc::cli::kProceed) {
    return parsed;
  }
  if (o.scenario_path.empty()) {
    return plc::cli::bad_usage(kProgram, "--scenario FILE is required");
  }
  if (!o.run.record_link_path.empty() && !o.fast) {
    // In real time the link is the PLC processes' bus: record it with candump.
    return plc::cli::bad_usage(kProgram, "--record-link needs --fast (in real time: candump)");
  }
  sim::Scenario scenario;
  std::string error;
  if (!sim::load_scenario_file(o.scenario_path, scenario, error)) {
    (void)std::fprintf(stderr, "sim: scenario refused: %s\n", error.c_str());
    return 2;
  }
  if (o.config.empty()) {
    if (scenario.cell.empty()) {
      return plc::cli::bad_usage(kProgram, "no --config and the scenario names no cell");
    }
    o.config = scenario.cell;
  } else if (!scenario.cell.empty() && scenario.cell != o.config) {
    (void)std::fprintf(stderr, "sim: note: %s is written for the cell %s; running it on %s\n",
                       o.scenario_path.c_str(), scenario.cell.c_str(), o.config.c_str());
  }
  const hal::Expected<plc::CellConfig, plc::LoadError> loaded =
      plc::cli::load_cell(kProgram, o.config.c_str());
  if (!loaded) {
    return 2;
  }
  const plc::CellConfig& cell = loaded.value();
  if (!o.fast) {
    enter_realtime(o.rt_priority);
  }
  const sim::RunResult r =
      o.fast ? sim::run_fast(cell, scenario, o.run) : sim::run_realtime(cell, scenario, o.run);
  if (!r.ran) {
    (void)std::fprintf(stderr, "sim: %s\n", r.error.c_str());
    return 2;
  }
  if (o.truth) {
    (void)std::printf("%s\n", sim::truth_line(scenario, r.observed).c_str());
  }
  (void)std::printf("%s\n", r.summary.c_str());
  return r.matches ? 0 : 1;
}
