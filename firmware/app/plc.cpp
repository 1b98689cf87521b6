/**
 * @file plc.cpp
 * @brief `plc --channel a|b --config FILE [--field IF] [--link IF] [--events FILE]`:
 * one channel of the safety PLC as a Linux process on SocketCAN.
 *
 * Reads the field bus and the internal link, runs the channel's cycle engine
 * (firmware/engine/cycle_engine.hpp), sends this channel's STO half every
 * cycle. SCHED_FIFO and mlockall when permitted (a warning when not).
 * SIGINT/SIGTERM: sends safe torque off and exits 0. Refuses to start (exit 2)
 * on a bad configuration, a missing interface or a kernel without CAN.
 */
#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>

#include "firmware/adapt/channel_cores.hpp"
#include "firmware/app/cli.hpp"
#include "firmware/config/config_loader.hpp"
#include "firmware/engine/cycle_engine.hpp"
#include "firmware/linux/json_events.hpp"
#include "firmware/linux/realtime.hpp"
#include "hal/linux_clock.hpp"
#include "hal/socketcan_port.hpp"
#ifdef PLC_FAULT_INJECTION
#include "firmware/app/fault_injection.hpp"
#endif

namespace {

volatile std::sig_atomic_t g_stop = 0;

void on_signal(int /*signal*/) {
  g_stop = 1;
}

#ifdef PLC_FAULT_INJECTION
#define PLC_NAME "plc-fi"
#define PLC_FI_SYNOPSIS "\n              [--fi MODE:AFTER[:PARAM]]"
#define PLC_FI_OPTION                                                               \
  "  --fi MODE:AFTER[:PARAM]\n"                                                     \
  "                   a deliberate fault of the channel from cycle AFTER on:\n"     \
  "                   wrong-result:N, stuck-safe:N or slow:N:US (fault-injection\n" \
  "                   build only, firmware/app/fault_injection.hpp)\n"
#else
#define PLC_NAME "plc"
#define PLC_FI_SYNOPSIS ""
#define PLC_FI_OPTION ""
#endif

constexpr const char* kUsage =
    "Usage: " PLC_NAME
    " --channel a|b --config FILE [--field IF] [--link IF] [--events FILE]" PLC_FI_SYNOPSIS
    "\n"
    "One channel of the safety PLC as a Linux process on SocketCAN: reads the\n"
    "field bus and the internal link, runs the channel's cycle engine and sends\n"
    "this channel's STO half every cycle (SCHED_FIFO 80 and mlockall when\n"
    "permitted). SIGINT or SIGTERM: sends safe torque off and exits.\n"
    "\n"
    "Options:\n"
    "  --channel a|b    the channel to run: a or b (two diverse implementations)\n"
    "  --config FILE    the cell file (TOML, docs/CONFIG.md)\n"
    "  --field IF       the field-bus interface (default: the cell's bus.field)\n"
    "  --link IF        the internal-link interface (default: the cell's bus.link)\n"
    "  --events FILE    write the event log to FILE (JSON lines; default: none)\n" PLC_FI_OPTION
    "  -h, --help       print this text and exit\n"
    "\n"
    "Exit status: 0 after SIGINT or SIGTERM; 1 when the event log could not be\n"
    "written completely (a write error, or its reader stalled at shutdown); 2 for\n"
    "a bad command line, a refused cell, an interface that cannot be opened or a\n"
    "kernel without CAN.\n";

enum : int {
  kOptChannel = plc::cli::kLongOnly,
  kOptConfig,
  kOptField,
  kOptLink,
  kOptEvents,
  kOptFault,
};

constexpr option kOptions[] = {
    {"channel", required_argument, nullptr, kOptChannel},
    {"config", required_argument, nullptr, kOptConfig},
    {"field", required_argument, nullptr, kOptField},
    {"link", required_argument, nullptr, kOptLink},
    {"events", required_argument, nullptr, kOptEvents},
#ifdef PLC_FAULT_INJECTION
    {"fi", required_argument, nullptr, kOptFault},
#endif
    {"help", no_argument, nullptr, 'h'},
    {nullptr, 0, nullptr, 0},
};

constexpr plc::cli::Program kProgram{PLC_NAME, kUsage, "-:h", kOptions};

struct Options {
  char channel{'\0'};
  const char* config{nullptr};
  const char* field{nullptr};
  const char* link{nullptr};
  const char* events{nullptr};
#ifdef PLC_FAULT_INJECTION
  plc::FaultPlan fault{};  ///< --fi (plc-fi only)
#endif
};

/// One option of the command line (plc::cli::parse's handler).
int on_option(Options& o, int c, const char* arg) {
  switch (c) {
    case kOptChannel:
      if (std::strcmp(arg, "a") != 0 && std::strcmp(arg, "b") != 0) {
        return plc::cli::bad_value(kProgram, "--channel", arg, "is neither a nor b");
      }
      o.channel = arg[0];
      return plc::cli::kProceed;
    case kOptConfig:
      o.config = arg;
      return plc::cli::kProceed;
    case kOptField:
      o.field = arg;
      return plc::cli::kProceed;
    case kOptLink:
      o.link = arg;
      return plc::cli::kProceed;
    case kOptEvents:
      o.events = arg;
      return plc::cli::kProceed;
#ifdef PLC_FAULT_INJECTION
    case kOptFault:
      if (!plc::parse_fault_plan(arg, o.fault)) {
        return plc::cli::bad_value(kProgram, "--fi", arg,
                                   "is not wrong-result:N, stuck-safe:N or slow:N:US");
      }
      return plc::cli::kProceed;
#endif
    default:
      return plc::cli::unexpected(kProgram, arg);
  }
}

/// @return plc::cli::kProceed, or the exit status (usage printed).
int parse(int argc, char** argv, Options& o) {
  const int status = plc::cli::parse(kProgram, argc, argv,
                                     [&o](int c, const char* arg) { return on_option(o, c, arg); });
  if (status != plc::cli::kProceed) {
    return status;
  }
  if (o.channel == '\0') {
    return plc::cli::bad_usage(kProgram, "--channel a|b is required");
  }
  if (o.config == nullptr) {
    return plc::cli::bad_usage(kProgram, "--config FILE is required");
  }
  return plc::cli::kProceed;
}

bool open_port(hal::SocketCanPort& port, const char* name, const char* role) {
  const hal::CanStatus s = port.open(name);
  if (s != hal::CanStatus::kOk) {
    (void)std::fprintf(stderr, "plc: cannot open the %s interface %s: %s\n", role, name,
                       hal::can_status_name(s));
    return false;
  }
  return true;
}

/// The field-bus and link ports: the command line's interfaces, else the cell's.
bool open_ports(const Options& opt, const plc::CellConfig& cell, hal::SocketCanPort& field,
                hal::SocketCanPort& link) {
  const char* field_name = opt.field != nullptr ? opt.field : cell.bus.field.data();
  const char* link_name = opt.link != nullptr ? opt.link : cell.bus.link.data();
  return open_port(field, field_name, "field-bus") && open_port(link, link_name, "link");
}

/// Frames taken from one port per wake-up, so that the other is not starved.
constexpr std::size_t kMaxFramesPerWake = 256U;

/// The file of the event log named by --events. @return its descriptor,
/// -1 when there is none (a log that takes and drops everything), or -2 with
/// the reason printed
int open_event_log(const Options& opt) {
  if (opt.events == nullptr) {
    return -1;
  }
  // Opened blocking (a FIFO waits for its reader at start-up); the log makes
  // it non-blocking for the cyclic part.
  const int fd = ::open(opt.events, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    (void)std::fprintf(stderr, "plc: %s: %s\n", opt.events, std::strerror(errno));
    return -2;
  }
  return fd;
}

/// The channel's engine on the cell. @return false with the reason printed
bool start_engine(const Options& opt, const plc::CellConfig& cell, plc::CycleEngine& engine,
                  hal::SocketCanPort& field, hal::SocketCanPort& link, std::uint64_t now_us) {
  static plc::CoreA core_a;
  static plc::CoreB core_b;
  plc::ChannelCore& real_core = opt.channel == 'a' ? static_cast<plc::ChannelCore&>(core_a)
                                                   : static_cast<plc::ChannelCore&>(core_b);
#ifdef PLC_FAULT_INJECTION
  static plc::FaultyCore faulty{real_core, opt.fault};
  plc::ChannelCore& core = faulty;
#else
  plc::ChannelCore& core = real_core;
#endif
  const hal::Expected<void, plc::StartRefusal> up =
      engine.init(cell, opt.channel == 'a' ? plc::ChannelId::kA : plc::ChannelId::kB, core, field,
                  link, now_us);
  if (!up) {
    std::array<char, plc::kRefusalTextCapacity> why{};
    plc::describe(up.error(), why);
    (void)std::fprintf(stderr, "plc: channel %c refused the cell: %s\n", opt.channel, why.data());
    return false;
  }
  return true;
}

/**
 * The cyclic part, until SIGINT or SIGTERM: wait for a frame or the
 * engine's next deadline, hand the frames over (the engine sends its link
 * verdict and STO half from there), let time pass, and only then the log.
 * Nothing is allocated here.
 */
void run_cycles(plc::CycleEngine& engine, hal::SocketCanPort& field, hal::SocketCanPort& link,
                plc::JsonEventLog& log, const hal::MonotonicClock& clock) {
  pollfd fds[2] = {{field.native_handle(), POLLIN, 0}, {link.native_handle(), POLLIN, 0}};
  while (g_stop == 0) {
    const std::uint64_t now = clock.now_us();
    const std::uint64_t due = engine.next_deadline_us();
    // Wake at the engine's next deadline (frames wake it earlier), at the
    // latest after 10 ms to notice signals.
    const std::uint64_t wait_us = due > now ? (due - now > 10000U ? 10000U : due - now) : 0U;
    const timespec timeout{0, static_cast<long>(wait_us * 1000U)};
    const int ready = ::ppoll(fds, 2U, &timeout, nullptr);
    if (ready < 0 && g_stop == 0) {
      continue;  // EINTR by an unrelated signal
    }
    (void)hal::receive_queued(field, kMaxFramesPerWake,
                              [&engine](const hal::RxFrame& rx) { engine.on_field_frame(rx); });
    (void)hal::receive_queued(link, kMaxFramesPerWake,
                              [&engine](const hal::RxFrame& rx) { engine.on_link_frame(rx); });
    engine.poll(clock.now_us());
    // The cycle's verdict and STO half are out: now the log, which never waits.
    (void)engine.drain_events(log);
  }
}

/// Safe torque off, then the rest of the log: now it may wait for its
/// reader, about a second in all. @return whether every event was written
bool shut_down(plc::CycleEngine& engine, plc::JsonEventLog& log, std::uint64_t now_us) {
  engine.send_safe_stop(now_us);
  for (int round = 0; round < 100; ++round) {
    (void)engine.drain_events(log);
    if (log.finish() && engine.events().size() == 0U) {
      return true;
    }
  }
  (void)std::fprintf(stderr, "plc: the event log's reader is stalled: %zu events not written\n",
                     engine.events().size());
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  const int parsed = parse(argc, argv, opt);
  if (parsed != plc::cli::kProceed) {
    return parsed;
  }
  const hal::Expected<plc::CellConfig, plc::LoadError> loaded =
      plc::cli::load_cell(kProgram, opt.config);
  if (!loaded) {
    return 2;
  }
  const plc::CellConfig& cell = loaded.value();
  static hal::SocketCanPort field;
  static hal::SocketCanPort link;
  if (!open_ports(opt, cell, field, link)) {
    return 2;
  }
  const int events = open_event_log(opt);
  if (events == -2) {
    return 2;
  }
  static plc::JsonEventLog log{events, opt.channel};
  if (!log.make_non_blocking()) {
    (void)std::fprintf(stderr, "plc: event log %s: %s\n", opt.events, std::strerror(errno));
    return 2;
  }
  static plc::CycleEngine engine;
  const hal::MonotonicClock clock;
  if (!start_engine(opt, cell, engine, field, link, clock.now_us())) {
    return 2;
  }
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  (void)sigemptyset(&sa.sa_mask);
  // A log reader that goes away is a failed write (EPIPE), never the end of the channel.
  struct sigaction ignore {};
  ignore.sa_handler = SIG_IGN;
  (void)sigemptyset(&ignore.sa_mask);
  if (sigaction(SIGINT, &sa, nullptr) != 0 || sigaction(SIGTERM, &sa, nullptr) != 0 ||
      sigaction(SIGPIPE, &ignore, nullptr) != 0) {
    (void)std::fprintf(stderr, "plc: cannot install the signal handlers: %s\n",
                       std::strerror(errno));
    return 2;
  }
  (void)plc::enter_realtime(80, "plc");  // warns by itself when not permitted

  run_cycles(engine, field, link, log, clock);
  const bool complete = shut_down(engine, log, clock.now_us());
  if (events >= 0) {
    (void)::close(events);
  }
  return log.good() && complete ? 0 : 1;
}
