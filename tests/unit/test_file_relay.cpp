/**
 * @file test_file_relay.cpp
 * @brief The event log's relay to a regular file: what the log takes reaches
 * the file in order; a file that does not take its writes makes the log
 * refuse, never the cycle task wait; a failed write is reported; the
 * relay's thread leaves the stop signals to the cycle task.
 */
#include <dirent.h>
#include <fcntl.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "firmware/linux/file_relay.hpp"
#include "firmware/linux/json_events.hpp"
#include "tests/support/cmocka.hpp"

namespace {

/// A test that would wait forever fails instead.
constexpr unsigned kWatchdog_s = 30U;

plc::EngineEvent numbered(std::uint32_t n) {
  plc::EngineEvent e;
  e.time_us = n;
  e.kind = plc::EventKind::kRejected;
  e.check = "test";
  e.number = n;
  return e;
}

/// The "number" of each line of @p text, in order; -1 for a line without one.
std::vector<long> numbers_of(const std::string& text) {
  std::vector<long> out;
  std::size_t at = 0U;
  while (at < text.size()) {
    const std::size_t end = text.find('\n', at);
    const std::string line = text.substr(at, end == std::string::npos ? end : end - at);
    const std::size_t key = line.find("\"number\":");
    out.push_back(key == std::string::npos ? -1L
                                           : std::strtol(line.c_str() + key + 9U, nullptr, 10));
    at = end == std::string::npos ? text.size() : end + 1U;
  }
  return out;
}

std::string read_all(int fd) {
  std::string out;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n <= 0) {
      return out;
    }
    out.append(buf, static_cast<std::size_t>(n));
  }
}

void every_line_the_log_takes_reaches_the_file_in_order_once_the_relay_finishes(void** /*state*/) {
  (void)alarm(kWatchdog_s);
  char path[] = "/tmp/test_file_relay.XXXXXX";
  const int file = ::mkstemp(path);
  assert_true(file >= 0);
  plc::FileRelay relay;
  assert_true(relay.start(file));
  plc::JsonEventLog log{relay.input_fd(), 'a'};
  assert_true(log.make_non_blocking());
  for (std::uint32_t i = 0U; i < 500U; ++i) {
    assert_true(log.emit(numbered(i)));
    if (i % 10U == 9U) {
      assert_true(log.commit());
    }
  }
  assert_true(log.finish());
  assert_true(relay.finish());
  assert_int_equal(::lseek(file, 0, SEEK_SET), 0);
  const std::vector<long> got = numbers_of(read_all(file));
  assert_int_equal(got.size(), 500U);
  for (std::size_t i = 0U; i < got.size(); ++i) {
    assert_int_equal(got[i], static_cast<long>(i));
  }
  (void)::close(file);
  (void)::unlink(path);
}

void a_file_that_takes_no_writes_makes_the_log_refuse_and_never_the_cycle_task_wait(
    void** /*state*/) {
  (void)alarm(kWatchdog_s);  // a commit that waited for the file would end here
  // The "file": a pipe filled to the brim, so that the relay's write waits.
  int file[2];
  assert_int_equal(::pipe(file), 0);
  const int flags = ::fcntl(file[1], F_GETFL);
  assert_int_equal(::fcntl(file[1], F_SETFL, flags | O_NONBLOCK), 0);
  std::size_t prefill = 0U;
  const char filler[512] = {};
  for (ssize_t n = 1; n > 0;) {
    n = ::write(file[1], filler, sizeof filler);
    prefill += n > 0 ? static_cast<std::size_t>(n) : 0U;
  }
  assert_int_equal(::fcntl(file[1], F_SETFL, flags), 0);

  plc::FileRelay relay;
  assert_true(relay.start(file[1]));
  plc::JsonEventLog log{relay.input_fd(), 'a'};
  assert_true(log.make_non_blocking());
  // The log's descriptor is the relay's own: the file's stays blocking, as
  // a regular file's always is, whatever the log does to its descriptor.
  assert_int_equal(::fcntl(file[1], F_GETFL) & O_NONBLOCK, 0);
  std::uint32_t taken = 0U;
  bool refused = false;
  for (std::uint32_t i = 0U; i < 200000U && !refused; ++i) {
    refused = !log.emit(numbered(i));
    taken += refused ? 0U : 1U;
    (void)log.commit();
  }
  assert_true(refused);  // the relay's pipe filled: the log refused, nothing waited

  // The file takes its writes again: everything the log took arrives, in order.
  std::string received;
  std::thread reader{[&received, &file] { received = read_all(file[0]); }};
  assert_true(log.finish());
  assert_true(relay.finish());
  (void)::close(file[1]);
  reader.join();
  (void)::close(file[0]);
  assert_true(received.size() > prefill);
  const std::vector<long> got = numbers_of(received.substr(prefill));
  assert_int_equal(got.size(), taken);
  for (std::size_t i = 0U; i < got.size(); ++i) {
    assert_int_equal(got[i], static_cast<long>(i));
  }
}

void a_write_the_file_fails_makes_the_relay_report_a_loss(void** /*state*/) {
  (void)alarm(kWatchdog_s);
  const int full = ::open("/dev/full", O_WRONLY | O_CLOEXEC);
  assert_true(full >= 0);
  plc::FileRelay relay;
  assert_true(relay.start(full));
  plc::JsonEventLog log{relay.input_fd(), 'a'};
  assert_true(log.make_non_blocking());
  assert_true(log.emit(numbered(1U)));
  assert_true(log.finish());  // the pipe took it: the loss is the relay's to report
  assert_false(relay.finish());
  (void)::close(full);
}

/// The SigBlk mask of the thread named @p name, or 0 when there is none.
unsigned long long blocked_signals_of_thread(const char* name) {
  DIR* tasks = ::opendir("/proc/self/task");
  assert_non_null(tasks);
  unsigned long long mask = 0U;
  for (const dirent* d = ::readdir(tasks); d != nullptr; d = ::readdir(tasks)) {
    const std::string dir = std::string{"/proc/self/task/"} + d->d_name;
    FILE* comm = std::fopen((dir + "/comm").c_str(), "r");
    char got[32] = {};
    const bool named = comm != nullptr && std::fgets(got, sizeof got, comm) != nullptr &&
                       std::strncmp(got, name, std::strlen(name)) == 0;
    if (comm != nullptr) {
      (void)std::fclose(comm);
    }
    FILE* status = named ? std::fopen((dir + "/status").c_str(), "r") : nullptr;
    char line[256];
    while (status != nullptr && std::fgets(line, sizeof line, status) != nullptr) {
      if (std::strncmp(line, "SigBlk:", 7U) == 0) {
        mask = std::strtoull(line + 7, nullptr, 16);
      }
    }
    if (status != nullptr) {
      (void)std::fclose(status);
    }
  }
  (void)::closedir(tasks);
  return mask;
}

void the_relays_thread_blocks_every_stop_signal_so_that_the_cycle_tasks_wait_takes_them(
    void** /*state*/) {
  (void)alarm(kWatchdog_s);
  char path[] = "/tmp/test_file_relay.XXXXXX";
  const int file = ::mkstemp(path);
  assert_true(file >= 0);
  plc::FileRelay relay;
  assert_true(relay.start(file));
  // A new thread starts with every signal blocked until it takes its
  // creator's mask: its mask is read only once it has copied a byte.
  const char byte = '\n';
  assert_int_equal(::write(relay.input_fd(), &byte, 1U), 1);
  for (int i = 0; i < 10000 && ::lseek(file, 0, SEEK_END) < 1; ++i) {
    (void)::usleep(1000U);
  }
  assert_int_equal(::lseek(file, 0, SEEK_END), 1);
  const unsigned long long blocked = blocked_signals_of_thread("plc-log");
  for (const int sig : {SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGPIPE}) {
    assert_true((blocked >> (sig - 1)) & 1U);
  }
  // The creator's own mask is as it was.
  sigset_t now;
  assert_int_equal(pthread_sigmask(SIG_SETMASK, nullptr, &now), 0);
  assert_int_equal(sigismember(&now, SIGINT), 0);
  assert_true(relay.finish());
  (void)::close(file);
  (void)::unlink(path);
}

void a_relay_never_started_has_no_input_and_finishes_without_a_loss(void** /*state*/) {
  plc::FileRelay relay;
  assert_int_equal(relay.input_fd(), -1);
  assert_true(relay.finish());
}

void a_relay_refuses_a_file_that_is_no_descriptor(void** /*state*/) {
  plc::FileRelay relay;
  assert_false(relay.start(-1));
  assert_int_equal(relay.input_fd(), -1);
  assert_true(relay.finish());
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(every_line_the_log_takes_reaches_the_file_in_order_once_the_relay_finishes),
      cmocka_unit_test(
          a_file_that_takes_no_writes_makes_the_log_refuse_and_never_the_cycle_task_wait),
      cmocka_unit_test(a_write_the_file_fails_makes_the_relay_report_a_loss),
      cmocka_unit_test(
          the_relays_thread_blocks_every_stop_signal_so_that_the_cycle_tasks_wait_takes_them),
      cmocka_unit_test(a_relay_never_started_has_no_input_and_finishes_without_a_loss),
      cmocka_unit_test(a_relay_refuses_a_file_that_is_no_descriptor),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
