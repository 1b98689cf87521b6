/**
 * @file file_relay.cpp
 * @brief A regular file behind a pipe: the copying thread.
 */
#include "firmware/linux/file_relay.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>

namespace plc {

FileRelay::~FileRelay() {
  (void)finish();
}

bool FileRelay::start(int file_fd) {
  if (running_ || file_fd < 0) {
    errno = EINVAL;
    return false;
  }
  int fds[2] = {-1, -1};
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    return false;
  }
  // A larger pipe rides out a longer stall of the file system; the
  // default is kept when the kernel refuses (an unprivileged process's limit).
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg): fcntl is the kernel's API
  (void)::fcntl(fds[1], F_SETPIPE_SZ, kPipeBytes);
  file_fd_ = file_fd;
  read_fd_ = fds[0];
  write_fd_ = fds[1];
  failed_.store(false);
  // The thread inherits the signal mask of its creator: every signal
  // blocked while it is created, the creator's own mask back afterwards.
  sigset_t all;
  sigset_t old;
  int rc = sigfillset(&all) == 0 ? pthread_sigmask(SIG_SETMASK, &all, &old) : EINVAL;
  if (rc == 0) {
    // A small stack: the thread's buffer is the relay's, and mlockall() locks
    // every stack of the process in memory.
    pthread_attr_t attr;
    rc = pthread_attr_init(&attr);
    if (rc == 0) {
      rc = pthread_attr_setstacksize(&attr, kStackBytes);
      rc = rc == 0 ? pthread_create(&thread_, &attr, &FileRelay::run, this) : rc;
      (void)pthread_attr_destroy(&attr);
    }
    (void)pthread_sigmask(SIG_SETMASK, &old, nullptr);
  }
  if (rc != 0) {
    (void)::close(read_fd_);
    (void)::close(write_fd_);
    read_fd_ = -1;
    write_fd_ = -1;
    file_fd_ = -1;
    errno = rc;
    return false;
  }
  (void)pthread_setname_np(thread_, "plc-log");
  running_ = true;
  return true;
}

bool FileRelay::finish() {
  if (!running_) {
    return !failed_.load();
  }
  (void)::close(write_fd_);  // the thread reads to the end, then returns
  write_fd_ = -1;
  (void)pthread_join(thread_, nullptr);
  running_ = false;
  (void)::close(read_fd_);
  read_fd_ = -1;
  return !failed_.load();
}

void* FileRelay::run(void* self) {
  static_cast<FileRelay*>(self)->copy();
  return nullptr;
}

void FileRelay::copy() {
  // Runs for the process's life: ends at the pipe's end (finish() closed
  // its write end) or on a read error; a write error loses what was read and is kept, and the
  // copying goes on, so that the pipe never fills behind a failed file.
  for (;;) {
    const ssize_t n = ::read(read_fd_, buffer_.data(), buffer_.size());
    if (n == 0) {
      return;
    }
    if (n < 0) {
      if (errno == EINTR) {
        continue;
      }
      failed_.store(true);
      return;
    }
    if (!write_all(buffer_.data(), static_cast<std::size_t>(n))) {
      failed_.store(true);
    }
  }
}

bool FileRelay::write_all(const char* data, std::size_t size) const {
  std::size_t done = 0U;
  while (done < size) {
    const ssize_t n = ::write(file_fd_, data + done, size - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
    } else if (n == 0 || errno != EINTR) {
      return false;  // a write of nothing would make no progress either
    }
  }
  return true;
}

}  // namespace plc
