/**
 * @file file_relay.hpp
 * @brief A regular file behind a pipe, for the event log of a PLC process.
 *
 * The kernel ignores O_NONBLOCK on a regular file (and a block device): a
 * write(2) there may take as long as the file system needs (writeback
 * throttling, a slow or frozen disk, a hard network mount), and the cycle
 * task must never wait for the log. The relay puts a pipe in front of the
 * file: the cycle task writes into the pipe, which refuses rather than waits
 * when full (the event log's own rule), and a writer process of its own
 * copies the pipe into the file and alone waits for the file system.
 *
 * Why a process and not a thread: it shares nothing with the PLC but the
 * pipe (its own address space: nothing it does can write the PLC's memory),
 * and it keeps copying after the PLC is killed, to the pipe's end, so a
 * killed PLC loses no line the pipe held.
 *
 * Contexts: start() runs in the PLC's start-up, single-threaded, before the
 * PLC takes SCHED_FIFO and locks its memory; finish() in its shutdown. The
 * writer closes every descriptor it inherits but its pipe and the file (the
 * ports' sockets among them) and puts stdin, stdout and stderr on
 * /dev/null, so that one outliving the PLC holds nothing of its
 * supervisor's; it takes an exclusive flock on the file, so that no second
 * relay writes into it while it lives; it sets itself to SCHED_OTHER at nice 19, whatever policy
 * the PLC was started with, so that it never takes the CPU from the cycle task (SCHED_IDLE could
 * starve the log for good on a busy host), and ignores the stop signals (a
 * terminal's ^C reaches the whole process group): it ends when the pipe
 * ends. start() returns only once the writer has taken that priority.
 */
#pragma once

#include <sys/types.h>

#include <cstddef>

namespace plc {

/// Copies a pipe into a file descriptor in a writer process of its own.
class FileRelay final {
 public:
  /// Bytes the writer copies per read of the pipe.
  static constexpr std::size_t kCopyBytes = 16384U;
  /// Bytes the pipe is asked to hold (the kernel's default, 64 KiB, if refused).
  static constexpr int kPipeBytes = 1 << 20;
  /// The writer's nice value: the lowest priority of SCHED_OTHER.
  static constexpr int kWriterNice = 19;
  /// How long finish() waits for the writer, in 1 ms steps.
  static constexpr int kFinishWait_ms = 1000;

  FileRelay() = default;
  FileRelay(const FileRelay&) = delete;
  FileRelay& operator=(const FileRelay&) = delete;
  FileRelay(FileRelay&&) = delete;
  FileRelay& operator=(FileRelay&&) = delete;
  /// Closes the pipe without waiting: the writer copies what it holds and ends.
  ~FileRelay();

  /**
   * @brief Start the writer, copying into @p file_fd (not owned). Call it
   * while the process has one thread; it sets SIGCHLD to its default.
   * @return false with errno set, nothing left running (EBUSY: another
   * writer holds the file; EPERM: the writer could not take its priority;
   * ECHILD: it ended before it was ready)
   */
  [[nodiscard]] bool start(int file_fd);

  /// The descriptor to write to: the pipe's write end (-1 before start()).
  [[nodiscard]] int input_fd() const { return write_fd_; }

  /// The writer process (0 before start() and once it has been reaped).
  [[nodiscard]] pid_t writer() const { return writer_; }

  /**
   * @brief Close the pipe and wait, kFinishWait_ms at most, for the writer to
   * copy everything and end. Called again after a timeout, it waits again.
   * @return true when the writer wrote every byte and ended (true for a
   * relay never started); false when a write failed or it has not ended yet
   */
  [[nodiscard]] bool finish();

 private:
  int write_fd_{-1};
  pid_t writer_{0};
  bool wrote_all_{true};
};

}  // namespace plc
