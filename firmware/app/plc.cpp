/**
 * @file plc.cpp
 * @brief `plc --channel a|b --config FILE [--field IF] [--link IF] [--events FILE]`:
 * one channel of the safety PLC as a Linux process on SocketCAN.
 *
 * Reads the field bus and the internal link, runs the channel's cycle engine
 * (firmware/engine/cycle_engine.hpp), sends this channel's STO half every
 * cycle. SCHED_FIFO and mlockall when permitted (a warning when not).
 * SIGINT, SIGTERM, SIGHUP or SIGQUIT: sends safe torque off, logs the system
 * calls it made per cycle (kHealth records "syscalls_per_cycle" and
 * "syscalls_by_source") and exits 0. A clock that cannot be read stops it
 * the same way, with a "clock" fault logged, and exit 3. Refuses to start
 * (exit 2) on a bad configuration, a missing interface, a kernel without CAN,
 * an event log it cannot open or start the writer of, signal handlers it
 * cannot install or a clock it cannot read.
 */
#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <limits>
#include <span>

#include "firmware/adapt/channel_cores.hpp"
#include "firmware/app/cli.hpp"
#include "firmware/config/config_loader.hpp"
#include "firmware/engine/cycle_engine.hpp"
#include "firmware/linux/calls_per_cycle.hpp"
#include "firmware/linux/file_relay.hpp"
#include "firmware/linux/json_events.hpp"
#include "firmware/linux/realtime.hpp"
#include "hal/linux_clock.hpp"
#include "hal/socketcan_port.hpp"
#ifdef PLC_FAULT_INJECTION
#include "firmware/app/fault_injection.hpp"
#endif

namespace {

volatile std::sig_atomic_t g_stop = 0;

/// The signals that stop the channel the orderly way, its torque-off half
/// sent first: an operator's ^C and ^\, a service manager's stop, a closed
/// terminal. Any other fatal signal kills the process, and the peer's
/// deadline and the drive's SCT then take torque off without it.
constexpr std::array<int, 4> kStopSignals = {SIGINT, SIGTERM, SIGHUP, SIGQUIT};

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
    "permitted). SIGINT, SIGTERM, SIGHUP or SIGQUIT: sends safe torque off and\n"
    "exits; the event log then ends with the system calls made per cycle\n"
    "(\"syscalls_per_cycle\").\n"
    "\n"
    "Options:\n"
    "  --channel a|b    the channel to run: a or b (two diverse implementations)\n"
    "  --config FILE    the cell file (TOML, docs/CONFIG.md)\n"
    "  --field IF       the field-bus interface (default: the cell's bus.field)\n"
    "  --link IF        the internal-link interface (default: the cell's bus.link)\n"
    "  --events FILE    write the event log to FILE (JSON lines; default: none)\n" PLC_FI_OPTION
    "  -h, --help       print this text and exit\n"
    "\n"
    "Exit status: 0 after a stop signal; 1 when the event log could not be\n"
    "written completely (a write error, or its reader stalled at shutdown); 2 for\n"
    "a bad command line, a refused cell, an interface that cannot be opened, a\n"
    "kernel without CAN, an event log that cannot be opened (or that another\n"
    "channel's writer still writes), signal handlers that cannot be installed\n"
    "or a clock that cannot be read; 3 when the clock could not be read while\n"
    "running (torque off sent first, a \"fault\" event \"clock\" logged), also\n"
    "when the log is incomplete too.\n";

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
/// The longest wait with nothing due (the engine's watchdog is due within
/// 1.5 T whenever it runs; signals end a wait at once).
constexpr std::uint64_t kMaxWait_us = 1000000U;

/// The system calls of the cyclic part, counted where they are made: the
/// loop's own waits and clock reads, the ports' and the log's.
struct LoopCalls {
  std::uint64_t wait{0U};
  std::uint64_t clock{0U};
};

/// Everything the process counts of its calls.
struct CallSources {
  const LoopCalls& loop;
  const hal::SocketCanPort& field;
  const hal::SocketCanPort& link;
  const plc::JsonEventLog& log;
  [[nodiscard]] std::uint64_t total() const {
    return loop.wait + loop.clock + field.system_calls() + link.system_calls() + log.system_calls();
  }
};

/// The file of the event log named by --events. @return its descriptor,
/// -1 when there is none (a log that takes and drops everything), or -2 with
/// the reason printed
int open_event_log(const Options& opt) {
  if (opt.events == nullptr) {
    return -1;
  }
  // Opened blocking (a FIFO waits for its reader at start-up); the log makes
  // it non-blocking for the cyclic part. Not truncated here: a regular file
  // is, once its writer holds it (log_descriptor).
  const int fd = ::open(opt.events, O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) {
    (void)std::fprintf(stderr, "plc: %s: %s\n", opt.events, std::strerror(errno));
    return -2;
  }
  return fd;
}

/**
 * The descriptor the event log writes to: @p events itself for a pipe or a
 * socket, or else (a regular file or a device: O_NONBLOCK is ignored there,
 * or a terminal may be held by flow control) the input of @p relay, whose
 * writer process alone waits for the file system; a regular file is
 * truncated once that writer holds it, never while an earlier channel's
 * writer still writes it. @return it, -1 for no log,
 * or -2 with the reason printed
 */
int log_descriptor(const Options& opt, int events, plc::FileRelay& relay) {
  if (events < 0) {
    return events;
  }
  struct stat st {};
  if (::fstat(events, &st) != 0) {
    (void)std::fprintf(stderr, "plc: event log %s: %s\n", opt.events, std::strerror(errno));
    return -2;
  }
  if (S_ISFIFO(st.st_mode) || S_ISSOCK(st.st_mode)) {
    return events;  // these honour O_NONBLOCK: the log refuses rather than waits by itself
  }
  if (!relay.start(events)) {
    const int err = errno;
    (void)std::fprintf(
        stderr, "plc: event log %s: %s\n", opt.events,
        err == EBUSY ? "another channel's writer still writes it" : "cannot start its writer");
    if (err != EBUSY) {
      (void)std::fprintf(stderr, "plc: event log writer: %s\n", std::strerror(err));
    }
    return -2;
  }
  if (S_ISREG(st.st_mode) && ::ftruncate(events, 0) != 0) {
    (void)std::fprintf(stderr, "plc: event log %s: %s\n", opt.events, std::strerror(errno));
    return -2;
  }
  return relay.input_fd();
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
 * The cyclic part, until a stop signal (kStopSignals): wait for a frame or the
 * engine's next deadline, take what the ready ports queued (the link's
 * first; a batch per system call; the engine sends its link verdict and STO
 * half from there), take the time (the ports' clock read after their last
 * read that brought frames, else one read of the clock), let time pass, and
 * only then the log, once no STO half of a decided cycle is waiting for the
 * peer's verdict. When the engine will judge something by that clock read (a
 * peer deadline, the watchdog, SRVT, SCT), both queues are taken once more
 * first: a channel held up after its receive (preempted after sending its
 * verdict, say) would otherwise vote on a clock past the peer deadline
 * while the peer's verdict, come in time, waits in the queue. In steady
 * state nothing is due at the clock read, and this costs no system call.
 * The frames carry the kernel's receive times, so SRVT and SCT are judged
 * on when they arrived. A deadline's wake-up may come late by the previous
 * wake-up's own work (the wait is computed from its time, which is before
 * the work on the frames of its last read); the engine judges it on the
 * fresh time. The stop signals are blocked except
 * inside the wait, so none is lost and none needs a periodic wake-up.
 * A clock that cannot be read (hal::clock_failure(), the ports' reads
 * included) ends the part before the engine is given the bad time: a channel
 * that cannot time its cycles must stop (the caller sends torque off).
 * Nothing is allocated here. @p start_us: the start-up's time, good.
 * @return the last time read that was good
 */
std::uint64_t run_cycles(plc::CycleEngine& engine, hal::SocketCanPort& field,
                         hal::SocketCanPort& link, plc::JsonEventLog& log,
                         const hal::MonotonicClock& clock, std::uint64_t start_us,
                         const sigset_t& wait_mask, LoopCalls& calls, const CallSources& sources,
                         plc::CallsPerCycle& per_cycle) {
  pollfd fds[2] = {{field.native_handle(), POLLIN, 0}, {link.native_handle(), POLLIN, 0}};
  ++calls.clock;
  std::uint64_t now = clock.now_us();
  std::uint64_t good_us = hal::clock_failure() == 0 ? now : start_us;
  while (g_stop == 0 && hal::clock_failure() == 0) {
    const std::uint64_t due = engine.next_deadline_us();
    const std::uint64_t wait_us =
        due > now ? (due - now > kMaxWait_us ? kMaxWait_us : due - now) : 0U;
    const timespec timeout{static_cast<time_t>(wait_us / 1000000U),
                           static_cast<long>((wait_us % 1000000U) * 1000U)};
    ++calls.wait;
    const int ready = ::ppoll(fds, 2U, &timeout, &wait_mask);
    if (ready > 0) {
      engine.receive_queued<hal::kRxBatchFrames>(link, fds[1].revents != 0, field,
                                                 fds[0].revents != 0, kMaxFramesPerWake);
    } else if (ready < 0 && errno != EINTR) {
      // The wait failed, so it says nothing of the queues: take both.
      engine.receive_queued<hal::kRxBatchFrames>(link, true, field, true, kMaxFramesPerWake);
    }
    // The ports read the clock after each read that brought frames: the
    // later of those reads stands for the clock read after the queues (no
    // frame of this wake came after it), so a wake with frames costs none.
    std::uint64_t read_us = now;
    const bool field_read = field.take_read_time(read_us);
    const bool link_read = link.take_read_time(read_us);
    if (field_read || link_read) {
      now = read_us;
    } else {
      ++calls.clock;
      now = clock.now_us();
    }
    if (hal::clock_failure() != 0) {
      break;
    }
    good_us = now;
    if (engine.due_at(now)) {
      engine.receive_queued<hal::kRxBatchFrames>(link, true, field, true, kMaxFramesPerWake);
      // These reads' times are not the clock's of this wake: taken here, so
      // that the next wake does not take them for its own.
      std::uint64_t unused_us = 0U;
      (void)field.take_read_time(unused_us);
      (void)link.take_read_time(unused_us);
      if (hal::clock_failure() != 0) {
        break;  // a read of the queues above failed its clock: not even this poll
      }
    }
    engine.poll(now);
    per_cycle.note(engine.cycles_voted(), sources.total());
    // The log, which never waits, with one write for all its lines; not
    // while the cycle's STO half waits for the peer's verdict.
    (void)plc::log_after_wake(engine, log);
  }
  return good_us;
}

/// A record of the exit (no bound): a health figure or the fault that stopped it.
plc::EngineEvent exit_event(plc::EventKind kind, std::uint64_t now_us, const char* check,
                            const char* detail, double value, std::uint64_t number) {
  plc::EngineEvent e;
  e.time_us = now_us;
  e.kind = kind;
  e.check = check;
  e.value = value;
  e.bound = std::numeric_limits<double>::quiet_NaN();
  e.detail = detail;
  e.number = number < UINT32_MAX ? static_cast<std::uint32_t>(number) : UINT32_MAX;
  return e;
}

/// A health record for the exit: the calls per cycle (@p detail: which figure).
plc::EngineEvent calls_event(std::uint64_t now_us, const char* check, const char* detail,
                             double value, std::uint64_t number) {
  return exit_event(plc::EventKind::kHealth, now_us, check, detail, value, number);
}

/// The exit's health records: the system calls per cycle (median, p99, max,
/// mean; number: the cycles counted) and the calls in all by source (value:
/// per voted cycle; number: the count).
std::array<plc::EngineEvent, 9> exit_health(const plc::CallsPerCycle& per_cycle,
                                            const LoopCalls& calls, const CallSources& sources,
                                            std::uint32_t voted, std::uint64_t now_us) {
  const double cycles = voted > 0U ? static_cast<double>(voted) : 1.0;
  const std::uint64_t n = per_cycle.cycles();
  const auto per = [cycles](std::uint64_t count) { return static_cast<double>(count) / cycles; };
  return {
      calls_event(now_us, "syscalls_per_cycle", "median", per_cycle.percentile(50U), n),
      calls_event(now_us, "syscalls_per_cycle", "p99", per_cycle.percentile(99U), n),
      calls_event(now_us, "syscalls_per_cycle", "max", per_cycle.max(), n),
      calls_event(now_us, "syscalls_per_cycle", "mean", per_cycle.mean(), n),
      calls_event(now_us, "syscalls_by_source", "wait", per(calls.wait), calls.wait),
      calls_event(now_us, "syscalls_by_source", "clock", per(calls.clock), calls.clock),
      calls_event(now_us, "syscalls_by_source", "field", per(sources.field.system_calls()),
                  sources.field.system_calls()),
      calls_event(now_us, "syscalls_by_source", "link", per(sources.link.system_calls()),
                  sources.link.system_calls()),
      calls_event(now_us, "syscalls_by_source", "log", per(sources.log.system_calls()),
                  sources.log.system_calls()),
  };
}

/// The fault that stops the channel when its clock cannot be read (kFault,
/// check "clock"; number: the errno of the first failed read).
plc::EngineEvent clock_fault_event(std::uint64_t now_us, int err) {
  return exit_event(plc::EventKind::kFault, now_us, "clock", "read_failed",
                    std::numeric_limits<double>::quiet_NaN(), static_cast<std::uint64_t>(err));
}

/// Safe torque off, then the rest of the log and @p closing (the exit's
/// records): now it may wait for its reader, about a second in all.
/// @return whether every event was written
bool shut_down(plc::CycleEngine& engine, plc::JsonEventLog& log, std::uint64_t now_us,
               std::span<const plc::EngineEvent> closing) {
  engine.send_safe_stop(now_us);
  std::size_t written = 0U;
  for (int round = 0; round < 100; ++round) {
    (void)engine.drain_events(log);
    while (engine.events().size() == 0U && written < closing.size() && log.emit(closing[written])) {
      ++written;
    }
    if (log.finish() && engine.events().size() == 0U && written == closing.size()) {
      return true;
    }
  }
  (void)std::fprintf(stderr, "plc: the event log's reader is stalled: %zu events not written\n",
                     engine.events().size() + closing.size() - written);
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
  static plc::FileRelay relay;
  const int log_fd = log_descriptor(opt, events, relay);
  if (log_fd == -2) {
    return 2;
  }
  static plc::JsonEventLog log{log_fd, opt.channel};
  if (!log.make_non_blocking()) {
    (void)std::fprintf(stderr, "plc: event log %s: %s\n", opt.events, std::strerror(errno));
    return 2;
  }
  static plc::CycleEngine engine;
  const hal::MonotonicClock clock;
  std::uint64_t start_us = 0U;
  if (!hal::read_monotonic_us(start_us)) {
    (void)std::fprintf(stderr, "plc: cannot read the monotonic clock: %s\n",
                       std::strerror(hal::clock_failure()));
    return 2;
  }
  if (!start_engine(opt, cell, engine, field, link, start_us)) {
    return 2;
  }
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  (void)sigemptyset(&sa.sa_mask);
  // A log reader that goes away is a failed write (EPIPE), never the end of the channel.
  struct sigaction ignore {};
  ignore.sa_handler = SIG_IGN;
  (void)sigemptyset(&ignore.sa_mask);
  // The stop signals arrive only inside the cyclic part's wait.
  sigset_t stop_signals;
  sigset_t wait_mask;
  bool installed = sigemptyset(&stop_signals) == 0;
  for (const int sig : kStopSignals) {
    installed = installed && sigaddset(&stop_signals, sig) == 0;
  }
  installed = installed && sigprocmask(SIG_BLOCK, &stop_signals, &wait_mask) == 0;
  for (const int sig : kStopSignals) {
    installed = installed && sigdelset(&wait_mask, sig) == 0 && sigaction(sig, &sa, nullptr) == 0;
  }
  if (!installed || sigaction(SIGPIPE, &ignore, nullptr) != 0) {
    (void)std::fprintf(stderr, "plc: cannot install the signal handlers: %s\n",
                       std::strerror(errno));
    return 2;
  }
  (void)plc::enter_realtime(80, "plc");  // warns by itself when not permitted

  LoopCalls calls;
  const CallSources sources{calls, field, link, log};
  static plc::CallsPerCycle per_cycle;
  const std::uint64_t good_us =
      run_cycles(engine, field, link, log, clock, start_us, wait_mask, calls, sources, per_cycle);
  std::uint64_t stop_us = good_us;
  const bool clock_ok = hal::clock_failure() == 0 && hal::read_monotonic_us(stop_us);
  if (!clock_ok) {
    stop_us = good_us;
  }
  // A clock fault first, then the exit's health records.
  std::array<plc::EngineEvent, 10> closing{};
  closing[0] = clock_fault_event(stop_us, hal::clock_failure());
  const std::array<plc::EngineEvent, 9> health =
      exit_health(per_cycle, calls, sources, engine.cycles_voted(), stop_us);
  std::copy(health.begin(), health.end(), closing.begin() + 1);
  const std::span<const plc::EngineEvent> all{closing};
  const bool logged = shut_down(engine, log, stop_us, clock_ok ? all.subspan(1U) : all);
  const bool relayed = relay.finish();  // the file has everything the relay held
  if (!relayed) {
    (void)std::fprintf(stderr,
                       "plc: event log %s: its writer failed a write or had not finished "
                       "within %d ms\n",
                       opt.events, plc::FileRelay::kFinishWait_ms);
  }
  const bool complete = relayed && logged;
  if (events >= 0) {
    (void)::close(events);
  }
  if (!clock_ok) {
    (void)std::fprintf(stderr,
                       "plc: the monotonic or wall clock cannot be read (%s): torque off sent, "
                       "channel stopped\n",
                       std::strerror(hal::clock_failure()));
    return 3;
  }
  return log.good() && complete ? 0 : 1;
}
