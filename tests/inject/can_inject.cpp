/**
 * @file can_inject.cpp
 * @brief build/bin/can-inject: the fault injector between two SocketCAN
 * interfaces (see options.cpp's help). This file is only the I/O: two
 * hal::SocketCanPort (one per side; a socket does not receive the frames it
 * sends itself, so forwarding cannot loop), a poll loop, the monotonic clock
 * (hal/linux_clock) that drives the Injector, the error-frame socket and the
 * log. SIGINT or SIGTERM: the log is closed with a stop record, exit 0.
 */
#include <poll.h>
#include <signal.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#include "hal/linux_clock.hpp"
#include "hal/socketcan_port.hpp"
#include "tests/inject/error_frames.hpp"
#include "tests/inject/event_log.hpp"
#include "tests/inject/injector.hpp"
#include "tests/inject/options.hpp"

namespace {

constexpr int kExitFailure = 1;
/// Longest wait for frames when nothing is scheduled (keeps signals prompt).
constexpr std::uint64_t kMaxWaitUs = 100000U;
/// Frames read from one side before looking at the other and the schedule.
constexpr int kMaxReadsPerSide = 64;
/// poll() batches sent in a row before frames are read again.
constexpr int kMaxPollBatches = 64;

volatile std::sig_atomic_t g_stop = 0;

void on_signal(int /*signo*/) {
  g_stop = 1;
}

bool install_signals() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: ppoll returns EINTR at once
  return sigaction(SIGINT, &sa, nullptr) == 0 && sigaction(SIGTERM, &sa, nullptr) == 0;
}

/// Everything the loop works with.
class Bridge {
 public:
  explicit Bridge(const inject::Options& options) : options_(options) {}

  /// Open the ports, the error-frame socket and the log. False: message printed.
  bool open() {
    if (!open_port(robot_, "--robot", options_.robot_if) ||
        !open_port(plc_, "--plc", options_.plc_if)) {
      return false;
    }
    const bool needs_errors =
        std::any_of(options_.faults.begin(), options_.faults.end(),
                    [](const auto& f) { return f.kind == inject::FaultKind::kErrorFrame; });
    std::string error;
    if (needs_errors && !errors_.open(options_.plc_if, error)) {
      std::fprintf(stderr, "can-inject: %s\n", error.c_str());
      return false;
    }
    if (!log_.open(options_.log_path, error)) {
      std::fprintf(stderr, "can-inject: %s\n", error.c_str());
      return false;
    }
    return true;
  }

  /// The loop, until a signal. Returns the exit status.
  int run() {
    const std::uint64_t t_start = clock_.now_us();
    inject::InjectorConfig config;
    config.faults = options_.faults;
    config.origin_us = t_start + options_.start_delay_us;
    config.seed = options_.seed;
    config.random_rate = options_.random_rate;
    config.random_kinds = options_.random_kinds;
    inject::Injector injector(std::move(config));
    if (!write(
            inject::format_start(options_, t_start, t_start + options_.start_delay_us, offset()))) {
      return kExitFailure;
    }
    while (g_stop == 0) {
      std::uint64_t now = clock_.now_us();
      for (int i = 0; i < kMaxPollBatches; ++i) {
        const inject::Batch b = injector.poll(now);
        send(b);
        if (!b.full()) {
          break;
        }
      }
      if (!write_log(injector)) {
        return kExitFailure;
      }
      now = clock_.now_us();
      const std::uint64_t due = injector.next_due_us();
      const std::uint64_t wait_us = due <= now ? 0U : std::min(due - now, kMaxWaitUs);
      std::array<pollfd, 2> fds{
          {{robot_.native_handle(), POLLIN, 0}, {plc_.native_handle(), POLLIN, 0}}};
      const timespec timeout{static_cast<time_t>(wait_us / 1000000U),
                             static_cast<long>((wait_us % 1000000U) * 1000U)};
      const int ready = ::ppoll(fds.data(), fds.size(), &timeout, nullptr);
      if (ready < 0) {
        if (errno == EINTR) {
          continue;
        }
        std::fprintf(stderr, "can-inject: poll: %s\n", std::strerror(errno));
        return kExitFailure;
      }
      for (std::size_t s = 0U; s < fds.size(); ++s) {
        const auto side = s == 0U ? inject::Side::kRobot : inject::Side::kPlc;
        if ((fds[s].revents & (POLLERR | POLLHUP | POLLNVAL)) != 0) {
          std::fprintf(stderr, "can-inject: the %s interface failed (poll revents 0x%x)\n",
                       inject::side_name(side), static_cast<unsigned>(fds[s].revents));
          return kExitFailure;
        }
        if ((fds[s].revents & POLLIN) != 0 && !drain(injector, side)) {
          return kExitFailure;
        }
      }
    }
    const std::uint64_t now = clock_.now_us();
    injector.finish(now);
    if (!write_log(injector) ||
        !write(inject::format_stop(injector.counters(), io_, now, offset())) || !log_.close()) {
      std::fprintf(stderr, "can-inject: cannot write the log\n");
      return kExitFailure;
    }
    return 0;
  }

 private:
  static bool open_port(hal::SocketCanPort& port, const char* option, const std::string& ifname) {
    // CAN FD too: the wire forwards FD frames as they come.
    const hal::CanStatus st = port.open(ifname.c_str(), true);
    if (st != hal::CanStatus::kOk) {
      std::fprintf(stderr, "can-inject: %s %s: %s\n", option, ifname.c_str(),
                   hal::can_status_name(st));
      return false;
    }
    std::string error;
    if (!inject::mute_error_frames(port, error)) {
      std::fprintf(stderr, "can-inject: %s %s: %s\n", option, ifname.c_str(), error.c_str());
      return false;
    }
    return true;
  }

  [[nodiscard]] inject::ClockOffset offset() const {
    const std::uint64_t mono = clock_.now_us();
    const std::uint64_t real = hal::epoch_now_us();
    return inject::ClockOffset{static_cast<std::int64_t>(real) - static_cast<std::int64_t>(mono)};
  }

  bool write(const std::string& line) {
    if (!log_.write_line(line)) {
      std::fprintf(stderr, "can-inject: cannot write the log: %s\n", std::strerror(errno));
      return false;
    }
    return true;
  }

  bool write_log(inject::Injector& injector) {
    const std::vector<inject::LogEntry> entries = injector.take_log();
    if (entries.empty()) {
      return true;
    }
    const inject::ClockOffset clock = offset();
    for (const inject::LogEntry& e : entries) {
      if (!write(inject::format_entry(e, clock))) {
        return false;
      }
    }
    return true;
  }

  void send(const inject::Batch& batch) {
    for (const inject::Outgoing& o : batch) {
      const bool on_plc = o.to == inject::Side::kPlc;
      bool ok = false;
      if ((o.frame.flags & hal::kFlagError) != 0U) {
        std::array<std::uint8_t, 8> data{};
        std::copy_n(o.frame.data.begin(), data.size(), data.begin());
        std::string error;
        ok = on_plc && errors_.send(o.frame.id, data, error);
        if (!ok && !error_reported_) {
          std::fprintf(stderr, "can-inject: %s\n", error.c_str());
          error_reported_ = true;
        }
      } else {
        ok = (on_plc ? plc_ : robot_).send(o.frame) == hal::CanStatus::kOk;
      }
      if (!ok) {
        ++(on_plc ? io_.send_failed_plc : io_.send_failed_robot);
      }
    }
  }

  bool drain(inject::Injector& injector, inject::Side side) {
    hal::SocketCanPort& port = side == inject::Side::kRobot ? robot_ : plc_;
    for (int i = 0; i < kMaxReadsPerSide; ++i) {
      hal::RxFrame rx;
      const hal::CanStatus st = port.receive(rx, 0U);
      if (st == hal::CanStatus::kTimeout) {
        return true;
      }
      if (st != hal::CanStatus::kOk) {
        std::fprintf(stderr, "can-inject: receive on the %s side: %s\n", inject::side_name(side),
                     hal::can_status_name(st));
        return false;
      }
      // The kernel's receive time, in the monotonic base (never in the future).
      const std::uint64_t now = clock_.now_us();
      const std::uint64_t t = rx.rx_time_us == 0U ? now : std::min(rx.rx_time_us, now);
      send(injector.on_frame(rx.frame, side, t));
    }
    return true;
  }

  const inject::Options& options_;
  hal::MonotonicClock clock_;
  hal::SocketCanPort robot_;
  hal::SocketCanPort plc_;
  inject::ErrorFrameSender errors_;
  inject::EventLog log_;
  inject::IoCounters io_;
  bool error_reported_{false};
};

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args;
  for (int i = 1; i < argc; ++i) {
    args.emplace_back(argv[i]);
  }
  inject::Options options;
  std::string error;
  switch (inject::parse_options(args, options, error)) {
    case inject::ParseOutcome::kHelp:
      return std::fputs(inject::help_text(), stdout) >= 0 && std::fflush(stdout) == 0
                 ? 0
                 : inject::kExitUsage;
    case inject::ParseOutcome::kError:
      std::fprintf(stderr, "can-inject: %s\n", error.c_str());
      std::fputs(inject::usage_text(), stderr);
      return inject::kExitUsage;
    case inject::ParseOutcome::kRun:
      break;
  }
  if (!install_signals()) {
    std::fprintf(stderr, "can-inject: sigaction: %s\n", std::strerror(errno));
    return kExitFailure;
  }
  Bridge bridge(options);
  if (!bridge.open()) {
    return kExitFailure;
  }
  return bridge.run();
}
