/**
 * @file test_file_relay.cpp
 * @brief The event log's relay to a regular file: what the log takes reaches
 * the file in order, also when the PLC is killed; a file that does not take
 * its writes makes the log refuse, never the cycle task wait, and the
 * shutdown waits for it no longer than its bound; a failed write is
 * reported; the writer process ignores the stop signals and runs at the
 * lowest normal priority.
 */
#include <fcntl.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/wait.h>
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
#include "tests/support/events.hpp"
#include "tests/support/own_process.hpp"

namespace {

/// A test that would wait forever fails instead.
constexpr unsigned kWatchdog_s = 30U;

using testsupport::numbered;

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

/// A "file" that takes no writes: a pipe filled to the brim, so that the
/// writer's write waits, and the bytes that filled it.
struct StalledFile {
  int fds[2]{-1, -1};
  std::size_t prefill{0U};
};

StalledFile stalled_file() {
  StalledFile f;
  assert_int_equal(::pipe(f.fds), 0);
  const int flags = ::fcntl(f.fds[1], F_GETFL);
  assert_int_equal(::fcntl(f.fds[1], F_SETFL, flags | O_NONBLOCK), 0);
  const char filler[512] = {};
  for (ssize_t n = 1; n > 0;) {
    n = ::write(f.fds[1], filler, sizeof filler);
    f.prefill += n > 0 ? static_cast<std::size_t>(n) : 0U;
  }
  assert_int_equal(::fcntl(f.fds[1], F_SETFL, flags), 0);
  return f;
}

/// Emit and commit until the log refuses (at most 200,000 events). @return
/// the events it took, 0 if it never refused
std::uint32_t emit_until_refused(plc::JsonEventLog& log) {
  for (std::uint32_t i = 0U; i < 200000U; ++i) {
    if (!log.emit(numbered(i))) {
      return i;
    }
    (void)log.commit();
  }
  return 0U;
}

void a_file_that_takes_no_writes_makes_the_log_refuse_and_never_the_cycle_task_wait(
    void** /*state*/) {
  (void)alarm(kWatchdog_s);  // a commit that waited for the file would end here
  StalledFile file = stalled_file();
  plc::FileRelay relay;
  assert_true(relay.start(file.fds[1]));
  plc::JsonEventLog log{relay.input_fd(), 'a'};
  assert_true(log.make_non_blocking());
  // The log's descriptor is the relay's own: the file's stays blocking, as
  // a regular file's always is, whatever the log does to its descriptor.
  assert_int_equal(::fcntl(file.fds[1], F_GETFL) & O_NONBLOCK, 0);
  assert_true(emit_until_refused(log) > 0U);  // the relay's pipe filled: refused, not waited
  (void)::close(file.fds[1]);
  (void)::close(file.fds[0]);  // the writer's write fails now: it ends
  (void)relay.finish();
}

void what_the_log_took_while_the_file_took_no_writes_reaches_it_in_order_once_it_does(
    void** /*state*/) {
  (void)alarm(kWatchdog_s);
  StalledFile file = stalled_file();
  plc::FileRelay relay;
  assert_true(relay.start(file.fds[1]));
  plc::JsonEventLog log{relay.input_fd(), 'a'};
  assert_true(log.make_non_blocking());
  const std::uint32_t taken = emit_until_refused(log);
  assert_true(taken > 0U);
  std::string received;
  std::thread reader{[&received, &file] { received = read_all(file.fds[0]); }};
  assert_true(log.finish());
  assert_true(relay.finish());
  (void)::close(file.fds[1]);  // the writer, ended, holds it no more: the reader's end
  reader.join();
  (void)::close(file.fds[0]);
  assert_true(received.size() > file.prefill);
  const std::vector<long> got = numbers_of(received.substr(file.prefill));
  assert_int_equal(got.size(), taken);
  for (std::size_t i = 0U; i < got.size(); ++i) {
    assert_int_equal(got[i], static_cast<long>(i));
  }
}

void a_writer_that_has_not_finished_within_its_bound_is_reported_and_finishes_alone(
    void** /*state*/) {
  (void)alarm(kWatchdog_s);  // a finish that waited for ever would end here
  StalledFile file = stalled_file();
  plc::FileRelay relay;
  assert_true(relay.start(file.fds[1]));
  const char line[] = "a line the stalled file cannot take\n";
  assert_int_equal(::write(relay.input_fd(), line, sizeof line - 1U),
                   static_cast<ssize_t>(sizeof line - 1U));
  assert_false(relay.finish());  // after its bound, not for ever
  assert_true(relay.writer() != 0);
  const std::string received = [&file] {
    (void)::close(file.fds[1]);
    return read_all(file.fds[0]);  // the file takes its writes again
  }();
  (void)::close(file.fds[0]);
  assert_true(relay.finish());  // it ended by itself, everything written
  assert_string_equal(received.substr(file.prefill).c_str(), line);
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
  assert_true(log.finish());  // the pipe took it: the loss is the writer's to report
  assert_false(relay.finish());
  (void)::close(full);
}

void what_the_pipe_holds_reaches_the_file_though_the_plc_is_killed(void** /*state*/) {
  (void)alarm(kWatchdog_s);
  // The file takes no writes until the PLC is dead: every line is still in
  // the relay's pipe when it is killed.
  StalledFile file = stalled_file();
  const pid_t plc = ::fork();
  assert_true(plc >= 0);
  if (plc == 0) {  // the PLC: 300 lines into the relay, then killed
    plc::FileRelay relay;
    if (!relay.start(file.fds[1])) {
      ::_exit(1);
    }
    for (std::uint32_t i = 0U; i < 300U; ++i) {
      const std::string text = "{\"number\":" + std::to_string(i) + "}\n";
      if (::write(relay.input_fd(), text.data(), text.size()) !=
          static_cast<ssize_t>(text.size())) {
        ::_exit(1);
      }
    }
    (void)::raise(SIGKILL);
  }
  (void)::close(file.fds[1]);  // the writer's copy is the last write end
  int status = 0;
  assert_int_equal(::waitpid(plc, &status, 0), plc);
  assert_true(WIFSIGNALED(status));
  const std::string received = read_all(file.fds[0]);  // to the end: the writer has ended
  (void)::close(file.fds[0]);
  assert_true(received.size() > file.prefill);
  const std::string lines = received.substr(file.prefill);
  assert_true(!lines.empty() && lines.back() == '\n');
  const std::vector<long> got = numbers_of(lines);
  assert_int_equal(got.size(), 300U);
  for (std::size_t i = 0U; i < got.size(); ++i) {
    assert_int_equal(got[i], static_cast<long>(i));
  }
}

void a_file_that_another_writer_still_writes_is_refused_until_that_writer_is_done(
    void** /*state*/) {
  (void)alarm(kWatchdog_s);
  char path[] = "/tmp/test_file_relay.XXXXXX";
  const int first_fd = ::mkstemp(path);
  assert_true(first_fd >= 0);
  plc::FileRelay first;
  assert_true(first.start(first_fd));
  const int second_fd = ::open(path, O_WRONLY | O_CLOEXEC);
  assert_true(second_fd >= 0);
  plc::FileRelay second;
  assert_false(second.start(second_fd));
  assert_int_equal(errno, EBUSY);
  assert_int_equal(second.input_fd(), -1);
  assert_true(first.finish());
  (void)::close(first_fd);  // the file's last holder but the second
  assert_true(second.start(second_fd));
  assert_true(second.finish());
  (void)::close(second_fd);
  (void)::unlink(path);
}

/// A line of /proc/PID/status as a mask ("SigIgn:", "SigBlk:"), or 0.
unsigned long long status_mask(pid_t pid, const char* key) {
  const std::string path = "/proc/" + std::to_string(pid) + "/status";
  FILE* status = std::fopen(path.c_str(), "r");
  assert_non_null(status);
  unsigned long long mask = 0U;
  char line[256];
  while (std::fgets(line, sizeof line, status) != nullptr) {
    if (std::strncmp(line, key, std::strlen(key)) == 0) {
      mask = std::strtoull(line + std::strlen(key), nullptr, 16);
    }
  }
  (void)std::fclose(status);
  return mask;
}

void the_writer_ignores_the_stop_signals_and_ends_only_with_its_pipe(void** /*state*/) {
  (void)alarm(kWatchdog_s);
  char path[] = "/tmp/test_file_relay.XXXXXX";
  const int file = ::mkstemp(path);
  assert_true(file >= 0);
  plc::FileRelay relay;
  assert_true(relay.start(file));  // returns once the writer has stepped aside
  const unsigned long long ignored = status_mask(relay.writer(), "SigIgn:");
  for (const int sig : {SIGINT, SIGTERM, SIGHUP, SIGQUIT}) {
    assert_true((ignored >> (sig - 1)) & 1U);
    assert_int_equal(::kill(relay.writer(), sig), 0);
  }
  const char line[] = "after the signals\n";
  assert_int_equal(::write(relay.input_fd(), line, sizeof line - 1U),
                   static_cast<ssize_t>(sizeof line - 1U));
  assert_true(relay.finish());
  assert_int_equal(::lseek(file, 0, SEEK_SET), 0);
  assert_string_equal(read_all(file).c_str(), line);
  (void)::close(file);
  (void)::unlink(path);
}

void the_writer_takes_the_normal_policy_at_the_lowest_priority_whatever_its_creators(
    void** /*state*/) {
  (void)alarm(kWatchdog_s);
  char path[] = "/tmp/test_file_relay.XXXXXX";
  const int file = ::mkstemp(path);
  assert_true(file >= 0);
  // Started from a SCHED_FIFO creator where that is permitted (as the PLC
  // may be, under chrt or a service manager).
  const int own_policy = sched_getscheduler(0);
  sched_param own{};
  assert_int_equal(sched_getparam(0, &own), 0);
  const sched_param fifo{10};
  const sched_param batch{0};
  // Else SCHED_BATCH, which any process may take: a policy other than the writer's all the same.
  const bool other_creator = sched_setscheduler(0, SCHED_FIFO, &fifo) == 0 ||
                             sched_setscheduler(0, SCHED_BATCH, &batch) == 0;
  assert_true(other_creator);
  plc::FileRelay relay;
  const bool started = relay.start(file);
  assert_int_equal(sched_setscheduler(0, own_policy, &own), 0);
  assert_true(started);
  assert_int_equal(sched_getscheduler(relay.writer()), SCHED_OTHER);
  errno = 0;
  assert_int_equal(getpriority(PRIO_PROCESS, static_cast<id_t>(relay.writer())),
                   plc::FileRelay::kWriterNice);
  assert_true(relay.finish());
  (void)::close(file);
  (void)::unlink(path);
}

void a_file_opened_where_stdout_was_still_gets_every_line(void** /*state*/) {
  (void)alarm(kWatchdog_s);
  testsupport::in_own_process([] {
    // A PLC started with stdout closed: its log's file takes descriptor 1.
    char path[] = "/tmp/test_file_relay.XXXXXX";
    (void)::close(STDOUT_FILENO);
    const int file = ::mkstemp(path);
    plc::FileRelay relay;
    const char line[] = "a line for the file at descriptor 1\n";
    const bool written = file == STDOUT_FILENO && relay.start(file) &&
                         ::write(relay.input_fd(), line, sizeof line - 1U) ==
                             static_cast<ssize_t>(sizeof line - 1U) &&
                         relay.finish();
    const bool read_back = ::lseek(file, 0, SEEK_SET) == 0 && read_all(file) == line;
    (void)::unlink(path);
    return written && read_back;
  });
}

void a_relay_never_started_has_no_input_and_finishes_without_a_loss(void** /*state*/) {
  plc::FileRelay relay;
  assert_int_equal(relay.input_fd(), -1);
  assert_int_equal(relay.writer(), 0);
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
      cmocka_unit_test(
          what_the_log_took_while_the_file_took_no_writes_reaches_it_in_order_once_it_does),
      cmocka_unit_test(
          a_writer_that_has_not_finished_within_its_bound_is_reported_and_finishes_alone),
      cmocka_unit_test(a_write_the_file_fails_makes_the_relay_report_a_loss),
      cmocka_unit_test(what_the_pipe_holds_reaches_the_file_though_the_plc_is_killed),
      cmocka_unit_test(
          a_file_that_another_writer_still_writes_is_refused_until_that_writer_is_done),
      cmocka_unit_test(the_writer_ignores_the_stop_signals_and_ends_only_with_its_pipe),
      cmocka_unit_test(
          the_writer_takes_the_normal_policy_at_the_lowest_priority_whatever_its_creators),
      cmocka_unit_test(a_file_opened_where_stdout_was_still_gets_every_line),
      cmocka_unit_test(a_relay_never_started_has_no_input_and_finishes_without_a_loss),
      cmocka_unit_test(a_relay_refuses_a_file_that_is_no_descriptor),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
