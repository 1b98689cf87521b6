/**
 * @file own_process.hpp
 * @brief A test body in a process of its own, for state that lasts a
 * process's life (a clock failure, once kept, is never cleared).
 */
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include "tests/support/cmocka.hpp"

namespace testsupport {

/// Run @p body in a child process; fail unless it exits 0 (body true).
inline void in_own_process(bool (*body)()) {
  const pid_t pid = fork();
  assert_true(pid >= 0);
  if (pid == 0) {
    _exit(body() ? 0 : 1);
  }
  int status = 0;
  assert_int_equal(waitpid(pid, &status, 0), pid);
  assert_true(WIFEXITED(status));
  assert_int_equal(WEXITSTATUS(status), 0);
}

}  // namespace testsupport
