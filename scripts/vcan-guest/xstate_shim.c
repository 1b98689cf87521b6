/*
 * xstate_shim.so: preloaded into linux.uml (user-mode-linux) by with-vcan.
 *
 * Why: UML keeps each guest process's FP/SIMD registers in a fixed buffer
 * and restores them with PTRACE_SETREGSET(NT_X86_XSTATE). The host kernel
 * accepts that request only with its own full standard-format XSAVE size;
 * on a CPU whose XSAVE area is larger than UML's buffer (AMX tile data makes
 * it 11,008 bytes) every restore fails with EFAULT and the guest's init dies
 * ("ptrace set fp regs failed, errno = 14").
 *
 * What: every SETREGSET(NT_X86_XSTATE) first reads the tracee's full state
 * (GETREGSET with a buffer the kernel clamps to its size), lays the caller's
 * bytes over its start and writes the full size. The caller's bytes decide
 * every register they cover (x87, SSE, AVX, AVX-512, PKRU and the XSAVE
 * header: they fit in UML's buffer); what lies past them, AMX tile
 * configuration and data, stays as the tracee has it. A UML guest cannot
 * enable AMX (it needs arch_prctl permission on the host), so that state is
 * always its initial one.
 *
 * The shim does this on every such request, also where the caller's buffer
 * is long enough, so that the same path runs on every host it is loaded on
 * (with-vcan loads it only where it is needed, or when asked to).
 *
 * UML issues these requests from its kernel thread, whose stack is small:
 * the full-state buffer is static, guarded by a spin lock.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <elf.h>
#include <errno.h>
#include <stdarg.h>
#include <string.h>
#include <sys/ptrace.h>
#include <sys/syscall.h>
#include <sys/types.h>
#include <sys/uio.h>
#include <unistd.h>

#ifndef NT_X86_XSTATE
#define NT_X86_XSTATE 0x202
#endif

/* Larger than any x86 standard-format XSAVE area to date (AMX: 11,008). */
enum { kFullStateBytes = 64 * 1024 };

typedef long (*ptrace_fn)(enum __ptrace_request, ...);

static unsigned char full_state[kFullStateBytes] __attribute__((aligned(64)));
static char full_state_busy;

static long raw_ptrace(long request, pid_t pid, void *addr, void *data) {
  return syscall(SYS_ptrace, request, pid, addr, data);
}

static long set_xstate_full(pid_t pid, const struct iovec *caller) {
  while (__atomic_test_and_set(&full_state_busy, __ATOMIC_ACQUIRE)) {
  }
  struct iovec full = {full_state, sizeof full_state};
  long rc = raw_ptrace(PTRACE_GETREGSET, pid, (void *)NT_X86_XSTATE, &full);
  if (rc == 0) {
    size_t n = caller->iov_len < full.iov_len ? caller->iov_len : full.iov_len;
    memcpy(full_state, caller->iov_base, n);
    rc = raw_ptrace(PTRACE_SETREGSET, pid, (void *)NT_X86_XSTATE, &full);
  }
  int saved = errno;
  __atomic_clear(&full_state_busy, __ATOMIC_RELEASE);
  errno = saved;
  return rc;
}

long ptrace(enum __ptrace_request request, ...) {
  va_list ap;
  va_start(ap, request);
  pid_t pid = va_arg(ap, pid_t);
  void *addr = va_arg(ap, void *);
  void *data = va_arg(ap, void *);
  va_end(ap);

  if (request == PTRACE_SETREGSET && (long)addr == NT_X86_XSTATE && data != NULL) {
    return set_xstate_full(pid, (const struct iovec *)data);
  }
  /* Everything else as libc does it (PEEK* return the word in glibc). */
  static ptrace_fn next;
  if (next == NULL) {
    void *sym = dlsym(RTLD_NEXT, "ptrace");
    memcpy(&next, &sym, sizeof next); /* POSIX: a data pointer to a function */
  }
  if (next == NULL) {
    errno = ENOSYS;
    return -1;
  }
  return next(request, pid, addr, data);
}
