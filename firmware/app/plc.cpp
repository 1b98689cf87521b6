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
#include <poll.h>

#include <array>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>

#include "firmware/adapt/channel_cores.hpp"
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

int usage() {
  (void)std::fprintf(
      stderr, "usage: plc --channel a|b --config FILE [--field IF] [--link IF] [--events FILE]\n");
  return 2;
}

struct Options {
  char channel{'\0'};
  const char* config{nullptr};
  const char* field{nullptr};
  const char* link{nullptr};
  const char* events{nullptr};
#ifdef PLC_FAULT_INJECTION
  const char* fault{nullptr};  ///< --fi (plc-fi only)
#endif
};

bool parse(int argc, char** argv, Options& o) {
  for (int i = 1; i + 1 < argc; i += 2) {
    const char* key = argv[i];
    const char* value = argv[i + 1];
    if (std::strcmp(key, "--channel") == 0 &&
        (std::strcmp(value, "a") == 0 || std::strcmp(value, "b") == 0)) {
      o.channel = value[0];
    } else if (std::strcmp(key, "--config") == 0) {
      o.config = value;
    } else if (std::strcmp(key, "--field") == 0) {
      o.field = value;
    } else if (std::strcmp(key, "--link") == 0) {
      o.link = value;
    } else if (std::strcmp(key, "--events") == 0) {
      o.events = value;
#ifdef PLC_FAULT_INJECTION
    } else if (std::strcmp(key, "--fi") == 0) {
      o.fault = value;
#endif
    } else {
      return false;
    }
  }
  return argc % 2 == 1 && o.channel != '\0' && o.config != nullptr;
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

/// Hand every frame already queued on @p port to @p handle (bounded per wake-up).
template <typename Handle>
void drain(hal::SocketCanPort& port, Handle handle) {
  hal::RxFrame rx;
  for (int n = 0; n < 256 && port.receive(rx, 0U) == hal::CanStatus::kOk; ++n) {
    handle(rx);
  }
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  if (!parse(argc, argv, opt)) {
    return usage();
  }
  const hal::Expected<plc::CellConfig, plc::LoadError> loaded = plc::load_cell_file(opt.config);
  if (!loaded) {
    (void)std::fprintf(stderr, "plc: configuration refused: %s\n", loaded.error().message.data());
    return 2;
  }
  const plc::CellConfig& cell = loaded.value();
  const char* field_name = opt.field != nullptr ? opt.field : cell.bus.field.data();
  const char* link_name = opt.link != nullptr ? opt.link : cell.bus.link.data();
  static hal::SocketCanPort field;
  static hal::SocketCanPort link;
  if (!open_port(field, field_name, "field-bus") || !open_port(link, link_name, "link")) {
    return 2;
  }
  std::FILE* events = nullptr;
  if (opt.events != nullptr) {
    events = std::fopen(opt.events, "w");
    if (events == nullptr) {
      (void)std::fprintf(stderr, "plc: cannot write the event log %s\n", opt.events);
      return 2;
    }
  }
  static plc::JsonEventLog log{events, opt.channel};
  static plc::CoreA core_a;
  static plc::CoreB core_b;
  plc::ChannelCore& real_core = opt.channel == 'a' ? static_cast<plc::ChannelCore&>(core_a)
                                                   : static_cast<plc::ChannelCore&>(core_b);
#ifdef PLC_FAULT_INJECTION
  plc::FaultPlan plan;
  if (opt.fault != nullptr && !plc::parse_fault_plan(opt.fault, plan)) {
    (void)std::fprintf(stderr, "plc-fi: bad --fi %s (wrong-result:N, stuck-safe:N, slow:N:US)\n",
                       opt.fault);
    return 2;
  }
  static plc::FaultyCore faulty{real_core, plan};
  plc::ChannelCore& core = faulty;
#else
  plc::ChannelCore& core = real_core;
#endif
  // The channel on its own first, for its reason; the engine takes it again.
  if (const hal::Expected<void, plc::ChannelRefusal> taken = core.init(cell); !taken) {
    std::array<char, plc::kRefusalTextCapacity> why{};
    plc::describe(taken.error(), why);
    (void)std::fprintf(stderr, "plc: cell refused: %s\n", why.data());
    return 2;
  }
  static plc::CycleEngine engine;
  const hal::MonotonicClock clock;
  if (!engine.init(cell, opt.channel == 'a' ? plc::ChannelId::kA : plc::ChannelId::kB, core, field,
                   link, events != nullptr ? &log : nullptr, clock.now_us())) {
    (void)std::fprintf(stderr,
                       "plc: channel %c's engine refused the cell: its SRDO receivers refused "
                       "cycle.srvt_ms or cycle.sct_ms, or the CAN filters were refused\n",
                       opt.channel);
    return 2;
  }
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  (void)sigemptyset(&sa.sa_mask);
  if (sigaction(SIGINT, &sa, nullptr) != 0 || sigaction(SIGTERM, &sa, nullptr) != 0) {
    (void)std::fprintf(stderr, "plc: cannot install the signal handlers\n");
    return 2;
  }
  (void)plc::enter_realtime(80, "plc");  // warns by itself when not permitted

  // Start-up done: from here on nothing is allocated.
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
    drain(field, [](const hal::RxFrame& rx) { engine.on_field_frame(rx); });
    drain(link, [](const hal::RxFrame& rx) { engine.on_link_frame(rx); });
    engine.poll(clock.now_us());
  }
  engine.send_safe_stop(clock.now_us());
  if (events != nullptr) {
    (void)std::fclose(events);
  }
  return log.good() ? 0 : 1;
}
