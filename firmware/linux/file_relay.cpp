/**
 * @file file_relay.cpp
 * @brief A regular file behind a pipe: the writer process.
 */
#include "firmware/linux/file_relay.hpp"

#include <fcntl.h>
#include <sched.h>
#include <sys/file.h>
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

/// Descriptors a writer closes one by one where close_range is refused.
constexpr unsigned int kMaxClosedOneByOne = 65536U;

/// Close the descriptors @p first..@p last: with close_range, or where the
/// kernel (before 5.9) or a seccomp profile refuses it, one by one up to the
/// descriptor limit (kMaxClosedOneByOne at most; those not open say EBADF).
void close_span(unsigned int first, unsigned int last) {
  if (first > last || ::close_range(first, last, 0) == 0) {
    return;
  }
  const long open_max = sysconf(_SC_OPEN_MAX);
  const unsigned int bound = open_max > 0 && open_max < static_cast<long>(kMaxClosedOneByOne)
                                 ? static_cast<unsigned int>(open_max)
                                 : kMaxClosedOneByOne;
  for (unsigned int fd = first; fd <= last && fd < bound; ++fd) {
    (void)::close(static_cast<int>(fd));
  }
}

/// Close every descriptor above stderr but the three of @p keep (ascending):
/// the writer holds no socket or file of the PLC's.
void close_all_but(const std::array<int, 3>& keep) {
  unsigned int first = 3U;
  for (const int fd : keep) {
    const auto k = static_cast<unsigned int>(fd);
    if (k > first) {
      close_span(first, k - 1U);
    }
    first = k + 1U > first ? k + 1U : first;
  }
  close_span(first, ~0U);
}

/// stdin, stdout and stderr onto /dev/null: a writer that outlives the PLC
/// (a stalled file) must not hold its supervisor's pipes open.
bool quiet_stdio() {
  const int null_fd = ::open("/dev/null", O_RDWR | O_CLOEXEC);
  if (null_fd < 0) {
    return false;
  }
  bool ok = true;
  for (const int fd : {STDIN_FILENO, STDOUT_FILENO, STDERR_FILENO}) {
    ok = ::dup2(null_fd, fd) == fd && ok;
  }
  return (null_fd <= STDERR_FILENO || ::close(null_fd) == 0) && ok;
}

/// The PLC's ends of the pipes, as the writer inherits them.
struct PlcEnds {
  int data_write{-1};
  int ready_read{-1};
};

/// The writer: the pipe into the file until the pipe's end. Exit status 0
/// when every byte was written, 1 when a write failed, 2 when it could not
/// take its place (and so copied nothing).
[[noreturn]] void run_writer(int read_fd, int file_fd, int ready_fd, PlcEnds plc) {
  // The pipe ends only once no write end is left: the PLC's copy in here must go.
  if (::close(plc.data_write) != 0 || ::close(plc.ready_read) != 0) {
    ::_exit(2);
  }
  // A PLC started with stdio closed may hold the file or a pipe end there:
  // above stderr first, before /dev/null takes those places.
  for (int* fd : {&read_fd, &file_fd, &ready_fd}) {
    // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg): fcntl is the kernel's API
    *fd = *fd > STDERR_FILENO ? *fd : ::fcntl(*fd, F_DUPFD_CLOEXEC, STDERR_FILENO + 1);
    if (*fd < 0) {
      ::_exit(2);
    }
  }
  if (!quiet_stdio()) {
    ::_exit(2);
  }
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
  // One writer per file: the lock belongs to the open file, which the writer
  // shares, so it is held until the writer too has closed it (one that
  // outlived an earlier PLC would otherwise write over the new log).
  if (::flock(file_fd, LOCK_EX | LOCK_NB) != 0) {
    errno = errno == EWOULDBLOCK ? EBUSY : errno;
    return false;
  }
  // The writer is reaped here: a SIGCHLD ignored by inheritance would have
  // the kernel reap it, and its result lost.
  struct sigaction child {};
  child.sa_handler = SIG_DFL;
  int data[2] = {-1, -1};
  int ready[2] = {-1, -1};
  if (sigemptyset(&child.sa_mask) != 0 || ::sigaction(SIGCHLD, &child, nullptr) != 0 ||
      ::pipe2(data, O_CLOEXEC) != 0) {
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
    run_writer(data[0], file_fd, ready[1], PlcEnds{data[1], ready[0]});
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
    errno = word == kNoPriority ? EPERM : ECHILD;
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
