/**
 * @file app_main.cpp
 * @brief `sim --config FILE --scenario FILE [--field IF] [--record LOG]
 * [--csv FILE] [--program FILE] [--fast] [--latency-us N] [--truth]`: the plant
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
 * per cycle (runner.hpp), --record a candump log of the field bus, --program
 * the taught program. --config may be left out when the scenario names its
 * cell. Prints a one-line summary (with --truth, first a line with the
 * simulator's own truth: the first check that failed in its computation and
 * the peak joint ratios); exit 0 when the outcome is the expected one, 1 when
 * it is not, 2 on bad input.
 */
#include <sched.h>
#include <sys/mman.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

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
    (void)std::fprintf(stderr, "sim: warning: cannot lock memory (mlockall)\n");
  }
  sched_param sp{};
  sp.sched_priority = priority;
  if (::sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
    (void)std::fprintf(stderr, "sim: warning: cannot run at SCHED_FIFO %d\n", priority);
  }
}

/// SCHED_FIFO priority of a real-time run unless --rt-priority says otherwise:
/// above the PLC's channels (80), as the drives and the handle, which have
/// CPUs of their own on a real machine, never wait for the PLC.
constexpr int kDefaultPriority = 90;

int usage() {
  (void)std::fprintf(stderr,
                     "usage: sim --config FILE --scenario FILE [--field IF] [--record LOG] "
                     "[--csv FILE] [--program FILE] [--fast] [--latency-us N] [--rt-priority P] "
                     "[--truth]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string config;
  std::string scenario_path;
  bool fast = false;
  bool truth = false;
  int rt_priority = kDefaultPriority;
  sim::RunOptions opt;
  for (int i = 1; i < argc; ++i) {
    const std::string key = argv[i];
    if (key == "--fast") {
      fast = true;
      continue;
    }
    if (key == "--truth") {
      truth = true;
      continue;
    }
    if (i + 1 >= argc) {
      return usage();
    }
    const std::string value = argv[++i];
    if (key == "--config") {
      config = value;
    } else if (key == "--scenario") {
      scenario_path = value;
    } else if (key == "--field") {
      opt.field_if = value;
    } else if (key == "--record") {
      opt.record_path = value;
    } else if (key == "--csv") {
      opt.csv_path = value;
    } else if (key == "--program") {
      opt.program_out = value;
    } else if (key == "--rt-priority") {
      char* end = nullptr;
      const long v = std::strtol(value.c_str(), &end, 10);
      if (end == value.c_str() || *end != '\0' || v < 0 || v > 99) {
        return usage();
      }
      rt_priority = static_cast<int>(v);
    } else if (key == "--latency-us") {
      char* end = nullptr;
      const unsigned long v = std::strtoul(value.c_str(), &end, 10);
      if (end == value.c_str() || *end != '\0' || v > 1000000UL) {
        return usage();
      }
      opt.latency_us = static_cast<std::uint32_t>(v);
    } else {
      return usage();
    }
  }
  if (scenario_path.empty()) {
    return usage();
  }
  sim::Scenario scenario;
  std::string error;
  if (!sim::load_scenario_file(scenario_path, scenario, error)) {
    (void)std::fprintf(stderr, "sim: scenario refused: %s\n", error.c_str());
    return 2;
  }
  if (config.empty()) {
    if (scenario.cell.empty()) {
      (void)std::fprintf(stderr, "sim: no --config and the scenario names no cell\n");
      return usage();
    }
    config = scenario.cell;
  } else if (!scenario.cell.empty() && scenario.cell != config) {
    (void)std::fprintf(stderr, "sim: note: %s is written for the cell %s; running it on %s\n",
                       scenario_path.c_str(), scenario.cell.c_str(), config.c_str());
  }
  const hal::Expected<plc::CellConfig, plc::LoadError> loaded = plc::load_cell_file(config.c_str());
  if (!loaded) {
    (void)std::fprintf(stderr, "sim: configuration refused: %s\n", loaded.error().message.data());
    return 2;
  }
  const plc::CellConfig& cell = loaded.value();
  if (!fast) {
    enter_realtime(rt_priority);
  }
  const sim::RunResult r =
      fast ? sim::run_fast(cell, scenario, opt) : sim::run_realtime(cell, scenario, opt);
  if (!r.ran) {
    (void)std::fprintf(stderr, "sim: %s\n", r.error.c_str());
    return 2;
  }
  if (truth) {
    (void)std::printf("%s\n", sim::truth_line(scenario, r.observed).c_str());
  }
  (void)std::printf("%s\n", r.summary.c_str());
  return r.matches ? 0 : 1;
}
