/**
 * @file e2e_echo.cpp
 * @brief The floor of the end-to-end reaction benchmark: a process on the
 * field bus that answers the last frame of every encoder cycle at once with
 * one frame, without computation and without the link.
 *
 *   e2e_echo [--iface IF] [--rt-priority P]
 *
 * It opens the bus through hal::SocketCanPort, the PLC's own socket set-up
 * (CAN_RAW_FILTER through set_filters, kernel receive timestamps,
 * SO_RXQ_OVFL), accepts only 0x10E (the inverted encoder frame of axis 6,
 * which e2e_reaction's player sends last in each cycle), runs at SCHED_FIFO
 * P (default 80, the PLC's priority; a warning when not permitted) with its
 * memory locked, sleeps in ppoll(2) on the socket and takes what is queued
 * with receive_batch (recvmmsg, as the PLC). For each 0x10E it sends one
 * frame 0x7E5, DLC 8, with the same eight bytes (the player's counter is
 * byte 6, inverted). `e2e_reaction --floor` measures
 * from the observer's timestamp of 0x10E to that of 0x7E5: one receive and
 * one send on the PLC's receive path, the least any reaction on this bus
 * and this kernel can take, so the PLC's reaction is read as a multiple of
 * it (tests/bench/e2e_reaction.sh).
 *
 * Once the socket is set up it prints one line on stdout (the script waits
 * for it). SIGINT and SIGTERM are blocked except inside ppoll, so a signal
 * ends the wait and the process exits 0 after one line of counts on stdout.
 * Exit status: 0 on SIGINT/SIGTERM, 2 on bad usage or a socket error.
 *
 * A test tool: outside the firmware's rules, but the loop takes no heap.
 */
#include <poll.h>
#include <sched.h>
#include <sys/mman.h>

#include <array>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>

#include "firmware/app/cli.hpp"
#include "hal/socketcan_port.hpp"

namespace {

constexpr std::uint32_t kLastFrameId = 0x10EU;  // inverted encoder frame of axis 6
constexpr std::uint32_t kAnswerId = 0x7E5U;
constexpr std::uint8_t kAnswerDlc = 8U;

constexpr const char* kUsage =
    "Usage: e2e_echo [--iface IF] [--rt-priority P]\n"
    "The floor of the end-to-end reaction benchmark: answers each 0x10E (the last\n"
    "frame of an encoder cycle of e2e_reaction's player) at once with one frame\n"
    "0x7E5, DLC 8, carrying the same 8 bytes; no computation, no link. Sockets as\n"
    "the PLC's (hal::SocketCanPort). Prints one line on stdout once listening and\n"
    "one line of counts at exit. Runs until SIGINT or SIGTERM.\n"
    "\n"
    "Options:\n"
    "  --iface IF        the field-bus interface (default vcan0)\n"
    "  --rt-priority P   SCHED_FIFO P and mlockall when permitted, 0..99 (0: none;\n"
    "                    default 80, the PLC's priority)\n"
    "  -h, --help        print this text and exit\n"
    "\n"
    "Exit status: 0 after SIGINT or SIGTERM; 2 for a bad command line or a socket\n"
    "error.\n";

enum : int {
  kOptIface = plc::cli::kLongOnly,
  kOptRtPriority,
};

constexpr option kOptions[] = {
    {"iface", required_argument, nullptr, kOptIface},
    {"rt-priority", required_argument, nullptr, kOptRtPriority},
    {"help", no_argument, nullptr, 'h'},
    {nullptr, 0, nullptr, 0},
};

constexpr plc::cli::Program kProgram{"e2e_echo", kUsage, "-:h", kOptions};

struct Options {
  std::string iface{"vcan0"};
  int rt_priority{80};
};

volatile std::sig_atomic_t g_stop = 0;

extern "C" void on_signal(int /*signo*/) {
  g_stop = 1;
}

int parse(int argc, char** argv, Options& o) {
  return plc::cli::parse(kProgram, argc, argv, [&o](int c, const char* value) {
    unsigned long p = 0U;
    switch (c) {
      case kOptIface:
        o.iface = value;
        return plc::cli::kProceed;
      case kOptRtPriority:
        if (!plc::cli::parse_unsigned(value, 0U, 99U, p)) {
          return plc::cli::bad_value(kProgram, "--rt-priority", value,
                                     "is not an integer in 0..99");
        }
        o.rt_priority = static_cast<int>(p);
        return plc::cli::kProceed;
      default:
        return plc::cli::unexpected(kProgram, value);
    }
  });
}

/// SCHED_FIFO and locked memory as the PLC takes them; @return what was got, for the start line.
std::string raise_priority(int priority) {
  if (priority == 0) {
    return "normal priority";
  }
  sched_param sp{};
  sp.sched_priority = priority;
  if (::sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
    const int err = errno;
    (void)std::fprintf(stderr,
                       "e2e_echo: warning: SCHED_FIFO %d not permitted (%s): normal priority\n",
                       priority, std::strerror(err));
    return "normal priority";
  }
  if (::mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    const int err = errno;
    (void)std::fprintf(stderr, "e2e_echo: warning: mlockall: %s\n", std::strerror(err));
  }
  return "SCHED_FIFO " + std::to_string(priority);
}

/// The counts of one run.
struct Counts {
  unsigned long answered{0U};
  unsigned long tx_full{0U};  ///< answers the full transmit queue refused
};

/// The answer to one received frame, when it is a 0x10E data frame.
/// @return kOk (answered, refused for a full queue, or not ours), else the send's error
hal::CanStatus answer(hal::SocketCanPort& port, const hal::CanFrame& in, Counts& counts) {
  if (in.id != kLastFrameId || in.flags != 0U) {
    return hal::CanStatus::kOk;  // an error frame (always delivered) or a remote frame
  }
  hal::CanFrame out{};
  out.id = kAnswerId;
  out.len = kAnswerDlc;
  std::memcpy(out.data.data(), in.data.data(), in.len < kAnswerDlc ? in.len : kAnswerDlc);
  const hal::CanStatus sent = port.send(out);
  if (sent == hal::CanStatus::kTxFull) {
    ++counts.tx_full;
    return hal::CanStatus::kOk;
  }
  if (sent == hal::CanStatus::kOk) {
    ++counts.answered;
  }
  return sent;
}

/// Answer what is queued, taken as the PLC takes it (receive_batch: one
/// recvmmsg per batch). @return kTimeout when all was read, else the error.
hal::CanStatus answer_queued(hal::SocketCanPort& port, Counts& counts) {
  std::array<hal::RxFrame, hal::kRxBatchFrames> batch{};
  for (;;) {
    const hal::BatchResult got = port.receive_batch(batch.data(), batch.size());
    for (std::size_t i = 0U; i < got.count; ++i) {
      const hal::CanStatus s = answer(port, batch[i].frame, counts);
      if (s != hal::CanStatus::kOk) {
        return s;
      }
    }
    if (got.status != hal::CanStatus::kOk) {
      return got.status;  // kTimeout: nothing was queued
    }
    if (got.count < batch.size()) {
      return hal::CanStatus::kTimeout;  // a short batch: the queue is empty
    }
  }
}

int run(const Options& opt) {
  sigset_t blocked;
  sigemptyset(&blocked);
  sigaddset(&blocked, SIGINT);
  sigaddset(&blocked, SIGTERM);
  // Blocked except inside ppoll: a signal can only end the wait, never cut a
  // receive or a send short.
  if (::sigprocmask(SIG_BLOCK, &blocked, nullptr) != 0) {
    std::perror("e2e_echo: sigprocmask");
    return 2;
  }
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  if (::sigaction(SIGINT, &sa, nullptr) != 0 || ::sigaction(SIGTERM, &sa, nullptr) != 0) {
    std::perror("e2e_echo: sigaction");
    return 2;
  }
  hal::SocketCanPort port;
  const hal::CanStatus opened = port.open(opt.iface.c_str());
  if (opened != hal::CanStatus::kOk) {
    (void)std::fprintf(stderr, "e2e_echo: %s: %s\n", opt.iface.c_str(),
                       hal::can_status_name(opened));
    return 2;
  }
  const hal::CanFilter only_last{kLastFrameId, 0x7FFU};
  const hal::CanStatus filtered = port.set_filters(&only_last, 1U);
  if (filtered != hal::CanStatus::kOk) {
    (void)std::fprintf(stderr, "e2e_echo: %s: filter: %s\n", opt.iface.c_str(),
                       hal::can_status_name(filtered));
    return 2;
  }
  const std::string priority = raise_priority(opt.rt_priority);
  (void)std::printf("e2e_echo: listening on %s for 0x%03X, answering 0x%03X (%s)\n",
                    opt.iface.c_str(), static_cast<unsigned>(kLastFrameId),
                    static_cast<unsigned>(kAnswerId), priority.c_str());
  (void)std::fflush(stdout);

  sigset_t none;
  sigemptyset(&none);
  Counts counts;
  hal::CanStatus status = hal::CanStatus::kOk;
  while (g_stop == 0) {
    pollfd pfd{port.native_handle(), POLLIN, 0};
    const int ready = ::ppoll(&pfd, 1U, nullptr, &none);
    if (ready < 0) {
      if (errno == EINTR) {
        continue;
      }
      std::perror("e2e_echo: ppoll");
      return 2;
    }
    if ((pfd.revents & (POLLERR | POLLHUP | POLLNVAL)) != 0) {
      (void)std::fprintf(stderr, "e2e_echo: %s: socket error (poll revents 0x%x)\n",
                         opt.iface.c_str(), static_cast<unsigned>(pfd.revents));
      return 2;
    }
    status = answer_queued(port, counts);
    if (status != hal::CanStatus::kTimeout) {
      (void)std::fprintf(stderr, "e2e_echo: %s: %s\n", opt.iface.c_str(),
                         hal::can_status_name(status));
      return 2;
    }
  }
  (void)std::printf(
      "e2e_echo: %lu frames answered, %lu answers refused (transmit queue full), %u "
      "frames lost by the receive queue (SO_RXQ_OVFL), %llu system calls of the port\n",
      counts.answered, counts.tx_full, port.health().rx_overflows,
      static_cast<unsigned long long>(port.system_calls()));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  const int parsed = parse(argc, argv, opt);
  if (parsed != plc::cli::kProceed) {
    return parsed;
  }
  return run(opt);
}
