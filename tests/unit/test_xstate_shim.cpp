/**
 * @file test_xstate_shim.cpp
 * @brief The ptrace shim preloaded into user-mode-linux (build/vcan-guest/
 * xstate_shim.so): a PTRACE_SETREGSET(NT_X86_XSTATE) shorter than the host's
 * XSAVE area, which the host kernel refuses, is completed from the tracee's
 * own state; the caller's bytes decide what they cover, the rest is kept.
 *
 * Any host can show it: a request of only the legacy area and the XSAVE
 * header (576 bytes) is shorter than every host's XSAVE area with AVX, as
 * UML's 4 KiB buffer is shorter than the 11,008 bytes of a host with AMX.
 */
#include <dlfcn.h>
#include <elf.h>
#include <signal.h>
#include <sys/ptrace.h>
#include <sys/syscall.h>
#include <sys/uio.h>
#include <sys/wait.h>
#include <unistd.h>
#include <cerrno>
#include <cstring>

#include <array>
#include <cstdint>

#include "tests/support/cmocka.hpp"

namespace {

constexpr const char* kShimPath = "build/vcan-guest/xstate_shim.so";
constexpr std::size_t kLegacyAndHeaderBytes = 576U;  // FXSAVE image + XSAVE header
constexpr std::size_t kXmm0Offset = 160U;            // in the FXSAVE image
constexpr std::size_t kYmmHi0Offset = 576U;          // AVX's first component
constexpr std::size_t kMaxStateBytes = 64U * 1024U;
constexpr long kXstate = NT_X86_XSTATE;

using PtraceFn = long (*)(enum __ptrace_request, ...);

struct Fixture {
  void* shim = nullptr;
  PtraceFn shim_ptrace = nullptr;
  pid_t child = -1;
};

/// A stopped tracee that does nothing: its registers are only read and written.
int setup(void** state) {
  auto* f = new Fixture;
  f->shim = dlopen(kShimPath, RTLD_NOW | RTLD_LOCAL);
  if (f->shim == nullptr) {
    print_error("dlopen %s: %s (make builds it)\n", kShimPath, dlerror());
    delete f;
    return -1;
  }
  f->shim_ptrace = reinterpret_cast<PtraceFn>(dlsym(f->shim, "ptrace"));
  f->child = fork();
  if (f->child == 0) {
    if (ptrace(PTRACE_TRACEME, 0, nullptr, nullptr) != 0) {
      _exit(1);  // ptrace refused here: the parent's wait sees an exit, not a stop
    }
    (void)raise(SIGSTOP);
    _exit(0);
  }
  int status = 0;
  if (f->child < 0 || f->shim_ptrace == nullptr || waitpid(f->child, &status, 0) != f->child ||
      !WIFSTOPPED(status)) {
    delete f;
    return -1;
  }
  *state = f;
  return 0;
}

int teardown(void** state) {
  auto* f = static_cast<Fixture*>(*state);
  (void)kill(f->child, SIGKILL);
  (void)waitpid(f->child, nullptr, 0);
  (void)dlclose(f->shim);
  delete f;
  return 0;
}

long raw_ptrace(long request, pid_t pid, long addr, void* data) {
  return syscall(SYS_ptrace, request, pid, addr, data);
}

struct State {
  alignas(64) std::array<unsigned char, kMaxStateBytes> bytes{};
  std::size_t size = 0U;
};

/// The tracee's full state, read past the shim; size is the host's XSAVE size.
State read_state(pid_t pid) {
  State s;
  iovec iov{s.bytes.data(), s.bytes.size()};
  assert_int_equal(raw_ptrace(PTRACE_GETREGSET, pid, kXstate, &iov), 0);
  s.size = iov.iov_len;
  return s;
}

void fill(State& s, std::size_t offset, unsigned char value) {
  std::memset(s.bytes.data() + offset, value, 16U);
}

bool holds(const State& s, std::size_t offset, unsigned char value) {
  for (std::size_t i = 0U; i < 16U; ++i) {
    if (s.bytes[offset + i] != value) {
      return false;
    }
  }
  return true;
}

bool host_has_avx(const State& s) {
  return s.size > kYmmHi0Offset + 16U;
}

void the_host_kernel_refuses_a_setregset_shorter_than_its_xsave_area(void** state) {
  const auto* f = static_cast<Fixture*>(*state);
  State s = read_state(f->child);
  if (s.size <= kLegacyAndHeaderBytes) {
    skip();  // no XSAVE area beyond the header: nothing shorter to refuse
  }
  iovec shorter{s.bytes.data(), kLegacyAndHeaderBytes};
  errno = 0;
  assert_int_equal(raw_ptrace(PTRACE_SETREGSET, f->child, kXstate, &shorter), -1);
  assert_int_equal(errno, EFAULT);
}

void through_the_shim_a_short_setregset_writes_the_registers_it_covers(void** state) {
  const auto* f = static_cast<Fixture*>(*state);
  State s = read_state(f->child);
  fill(s, kXmm0Offset, 0x5a);
  iovec shorter{s.bytes.data(), kLegacyAndHeaderBytes};
  assert_int_equal(f->shim_ptrace(PTRACE_SETREGSET, f->child, kXstate, &shorter), 0);
  assert_true(holds(read_state(f->child), kXmm0Offset, 0x5a));
}

void through_the_shim_registers_past_the_callers_buffer_keep_the_tracees_values(void** state) {
  const auto* f = static_cast<Fixture*>(*state);
  State s = read_state(f->child);
  if (!host_has_avx(s)) {
    skip();
  }
  fill(s, kYmmHi0Offset, 0xa5);
  s.bytes[512] |= 0x04U;  // XSTATE_BV: AVX state present
  iovec full{s.bytes.data(), s.size};
  assert_int_equal(raw_ptrace(PTRACE_SETREGSET, f->child, kXstate, &full), 0);

  State caller = read_state(f->child);
  fill(caller, kXmm0Offset, 0x3c);
  fill(caller, kYmmHi0Offset, 0x00);  // past the short buffer: must not be taken
  iovec shorter{caller.bytes.data(), kLegacyAndHeaderBytes};
  assert_int_equal(f->shim_ptrace(PTRACE_SETREGSET, f->child, kXstate, &shorter), 0);

  const State after = read_state(f->child);
  assert_true(holds(after, kXmm0Offset, 0x3c));
  assert_true(holds(after, kYmmHi0Offset, 0xa5));
}

void through_the_shim_a_buffer_longer_than_the_hosts_is_taken_to_the_hosts_size(void** state) {
  const auto* f = static_cast<Fixture*>(*state);
  State s = read_state(f->child);
  fill(s, kXmm0Offset, 0x77);
  iovec longer{s.bytes.data(), s.bytes.size()};
  assert_int_equal(f->shim_ptrace(PTRACE_SETREGSET, f->child, kXstate, &longer), 0);
  assert_true(holds(read_state(f->child), kXmm0Offset, 0x77));
}

void through_the_shim_other_requests_behave_as_libcs(void** state) {
  const auto* f = static_cast<Fixture*>(*state);
  // PEEKDATA returns the word (glibc's convention, not the raw system call's).
  static const long marker = 0x1234abcdL;
  errno = 0;
  const long word = f->shim_ptrace(PTRACE_PEEKDATA, f->child, &marker, nullptr);
  assert_int_equal(errno, 0);
  assert_int_equal(word, marker);
}

void through_the_shim_an_error_of_the_host_kernel_reaches_the_caller(void** state) {
  const auto* f = static_cast<Fixture*>(*state);
  State s = read_state(f->child);
  iovec shorter{s.bytes.data(), kLegacyAndHeaderBytes};
  errno = 0;
  assert_int_equal(f->shim_ptrace(PTRACE_SETREGSET, 0, kXstate, &shorter), -1);
  assert_int_equal(errno, ESRCH);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(the_host_kernel_refuses_a_setregset_shorter_than_its_xsave_area),
      cmocka_unit_test(through_the_shim_a_short_setregset_writes_the_registers_it_covers),
      cmocka_unit_test(through_the_shim_registers_past_the_callers_buffer_keep_the_tracees_values),
      cmocka_unit_test(through_the_shim_a_buffer_longer_than_the_hosts_is_taken_to_the_hosts_size),
      cmocka_unit_test(through_the_shim_other_requests_behave_as_libcs),
      cmocka_unit_test(through_the_shim_an_error_of_the_host_kernel_reaches_the_caller),
  };
  return cmocka_run_group_tests_name("xstate shim", tests, setup, teardown);
}
