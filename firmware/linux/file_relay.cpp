/**
 * @file file_relay.cpp
 * @brief A regular file behind a pipe: the writer process.
 */
#include "firmware/linux/file_relay.hpp"

#include <fcntl.h>
#include <sched.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <csignal>
#include <ctime>

namespace plc {
namespace {

/// The writer's word to start(): ready at its priority, or not.
constexpr char kReady = 'r';
constexpr char kNoPriority = 'p';

/// Write all @p size bytes to @p fd. @return false on an error
bool write_all(int fd, const char* data, std::size_t size) {
  std::size_t done = 0U;
  while (done < size) {
    const ssize_t n = ::write(fd, data + done, size - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
    } else if (n == 0 || errno != EINTR) {
      return false;  // a write of nothing would make no progress either
    }
  }
  return true;
}

/// Out of the PLC's way: the normal policy at the lowest priority, the stop
/// signals ignored (it ends with the pipe). @return whether it all took
bool step_aside() {
  bool ok = true;
  for (const int sig : {SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGPIPE}) {
    ok = ::signal(sig, SIG_IGN) != SIG_ERR && ok;
  }
  sigset_t none;
  ok = ok && sigemptyset(&none) == 0 && sigprocmask(SIG_SETMASK, &none, nullptr) == 0;
  const sched_param normal{};
  ok = ok && sched_setscheduler(0, SCHED_OTHER, &normal) == 0;
  ok = ok && setpriority(PRIO_PROCESS, 0, FileRelay::kWriterNice) == 0;
  // Named, so that it is told from the PLC in ps and /proc.
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg): prctl is the kernel's API
  (void)::prctl(PR_SET_NAME, "plc-log", 0, 0, 0);
  return ok;
}

/// Close every descriptor above stderr but the three of @p keep (ascending):
/// the writer holds no socket or file of the PLC's.
void close_all_but(const std::array<int, 3>& keep) {
  unsigned int first = 3U;
  for (const int fd : keep) {
    const auto k = static_cast<unsigned int>(fd);
    if (k > first) {
      (void)::close_range(first, k - 1U, 0);
    }
    first = k + 1U > first ? k + 1U : first;
  }
  (void)::close_range(first, ~0U, 0);
}

/// The writer: the pipe into the file until the pipe's end. Exit status 0
/// when every byte was written, 1 when a write failed, 2 when it could not
/// step aside (and so copied nothing).
[[noreturn]] void run_writer(int read_fd, int file_fd, int ready_fd) {
  std::array<int, 3> keep{read_fd, file_fd, ready_fd};
  std::sort(keep.begin(), keep.end());
  close_all_but(keep);
  const bool aside = step_aside();
  const char word = aside ? kReady : kNoPriority;
  const bool told = write_all(ready_fd, &word, 1U);
  (void)::close(ready_fd);
  if (!aside || !told) {
    ::_exit(2);
  }
  std::array<char, FileRelay::kCopyBytes> buffer{};
  bool failed = false;
  // Runs as long as the pipe: a write error loses what was read and is
  // kept, and the copying goes on, so that the pipe never fills behind a
  // failed file.
  for (;;) {
    const ssize_t n = ::read(read_fd, buffer.data(), buffer.size());
    if (n == 0) {
      ::_exit(failed ? 1 : 0);
    }
    if (n < 0 && errno != EINTR) {
      ::_exit(1);
    }
    if (n > 0 && !write_all(file_fd, buffer.data(), static_cast<std::size_t>(n))) {
      failed = true;
    }
  }
}

/// Read the writer's word, waiting for it (start-up may wait). @return it, or 0
char read_word(int fd) {
  char word = 0;
  for (int attempt = 0; attempt < 100; ++attempt) {  // a signal may interrupt the read
    const ssize_t n = ::read(fd, &word, 1U);
    if (n == 1) {
      return word;
    }
    if (n == 0 || errno != EINTR) {
      return 0;
    }
  }
  return 0;
}

void close_both(const int (&fds)[2]) {
  (void)::close(fds[0]);
  (void)::close(fds[1]);
}

}  // namespace

FileRelay::~FileRelay() {
  if (write_fd_ >= 0) {
    (void)::close(write_fd_);
  }
}

bool FileRelay::start(int file_fd) {
  if (writer_ != 0 || write_fd_ >= 0 || file_fd < 0) {
    errno = EINVAL;
    return false;
  }
  int data[2] = {-1, -1};
  int ready[2] = {-1, -1};
  if (::pipe2(data, O_CLOEXEC) != 0) {
    return false;
  }
  if (::pipe2(ready, O_CLOEXEC) != 0) {
    const int err = errno;
    close_both(data);
    errno = err;
    return false;
  }
  // A larger pipe rides out a longer stall of the file system; the
  // default is kept when the kernel refuses (an unprivileged process's limit).
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg): fcntl is the kernel's API
  (void)::fcntl(data[1], F_SETPIPE_SZ, kPipeBytes);
  const pid_t pid = ::fork();
  if (pid == 0) {
    // The pipe ends when the PLC's write end closes: the writer keeps none.
    run_writer(data[0], file_fd, ready[1]);
  }
  const int fork_errno = errno;
  // The PLC keeps only the write end: a writer that died makes its writes
  // fail (EPIPE), which the log reports, instead of filling the pipe.
  (void)::close(data[0]);
  (void)::close(ready[1]);
  if (pid < 0) {
    (void)::close(data[1]);
    (void)::close(ready[0]);
    errno = fork_errno;
    return false;
  }
  const char word = read_word(ready[0]);
  (void)::close(ready[0]);
  if (word != kReady) {
    (void)::close(data[1]);
    int status = 0;
    (void)::waitpid(pid, &status, 0);  // it has ended or is about to: nothing to copy
    errno = EPERM;
    return false;
  }
  write_fd_ = data[1];
  writer_ = pid;
  return true;
}

bool FileRelay::finish() {
  if (write_fd_ >= 0) {
    (void)::close(write_fd_);  // the writer reads to the end, then ends
    write_fd_ = -1;
  }
  if (writer_ == 0) {
    return wrote_all_;
  }
  const timespec step{0, 1000000L};
  for (int waited_ms = 0; waited_ms <= kFinishWait_ms; ++waited_ms) {
    int status = 0;
    const pid_t r = ::waitpid(writer_, &status, WNOHANG);
    if (r == writer_) {
      writer_ = 0;
      wrote_all_ = WIFEXITED(status) && WEXITSTATUS(status) == 0;
      return wrote_all_;
    }
    if (r < 0 && errno != EINTR) {
      writer_ = 0;  // not ours to wait for any more: its result is unknown
      wrote_all_ = false;
      return false;
    }
    (void)::nanosleep(&step, nullptr);
  }
  return false;  // still copying: it goes on alone
}

}  // namespace plc
