/**
 * @file file_relay.hpp
 * @brief A regular file behind a pipe, for the event log of a PLC process.
 *
 * The kernel ignores O_NONBLOCK on a regular file: a write(2) there may take
 * as long as the file system needs (writeback throttling, a slow disk), and
 * the cycle task must never wait for the log. The relay puts a pipe in
 * front of the file: the cycle task writes into the pipe, which refuses
 * rather than waits when full (the event log's own rule), and a thread of
 * the relay's copies the pipe into the file and alone waits for the file
 * system.
 *
 * Contexts: start() and finish() run in the process's start-up and
 * shutdown, in its main thread; the copying runs in the relay's thread,
 * which is created at start-up (its stack the only allocation), before the
 * main thread takes SCHED_FIFO, so it keeps the normal policy and runs when
 * the cycle task sleeps, and which blocks every signal, so that a stop
 * signal reaches the cycle task's wait.
 */
#pragma once

#include <pthread.h>

#include <array>
#include <atomic>
#include <cstddef>

namespace plc {

/// Copies a pipe into a file descriptor in a thread of its own.
class FileRelay final {
 public:
  /// Bytes the thread copies per read of the pipe.
  static constexpr std::size_t kCopyBytes = 16384U;
  /// The thread's stack.
  static constexpr std::size_t kStackBytes = 64U * 1024U;
  /// Bytes the pipe is asked to hold (the kernel's default, 64 KiB, if refused).
  static constexpr int kPipeBytes = 1 << 20;

  FileRelay() = default;
  FileRelay(const FileRelay&) = delete;
  FileRelay& operator=(const FileRelay&) = delete;
  FileRelay(FileRelay&&) = delete;
  FileRelay& operator=(FileRelay&&) = delete;
  /// A relay still running is finished (what it holds written).
  ~FileRelay();

  /// Relay into @p file_fd (not owned; any descriptor a write may block on).
  /// @return false with errno set, nothing started
  [[nodiscard]] bool start(int file_fd);

  /// The descriptor to write to: the pipe's write end (-1 before start()).
  [[nodiscard]] int input_fd() const { return write_fd_; }

  /**
   * @brief Close the pipe's write end and wait until the thread has written
   * everything it held and ended. @return false when a write to the file
   * failed, a byte was lost (true for a relay never started)
   */
  [[nodiscard]] bool finish();

 private:
  static void* run(void* self);
  /// The thread's work: the pipe into the file until the pipe's end.
  void copy();
  /// Write all @p size bytes to the file; @return false on an error
  [[nodiscard]] bool write_all(const char* data, std::size_t size) const;

  int file_fd_{-1};
  int read_fd_{-1};
  int write_fd_{-1};
  pthread_t thread_{};
  bool running_{false};
  std::atomic<bool> failed_{false};
  std::array<char, kCopyBytes> buffer_{};
};

}  // namespace plc
