/*
 * clock_fail.so: preloaded into a channel process (LD_PRELOAD) to make its
 * clock reads fail, for tests/vcan/clock_failure.sh.
 *   CLOCK_FAIL=monotonic|realtime  the clock whose reads fail
 *   CLOCK_FAIL_AFTER_MS=N          from N ms after the process's first clock
 *                                  read on (0: every read), with EINVAL
 * Reads of the other clocks, and of this one before the time, go to the C
 * library's clock_gettime.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef int (*clock_gettime_fn)(clockid_t, struct timespec*);

static clock_gettime_fn real_clock_gettime(void) {
  static _Atomic(clock_gettime_fn) real = NULL;
  clock_gettime_fn f = atomic_load(&real);
  if (f == NULL) {
    void* sym = dlsym(RTLD_NEXT, "clock_gettime");
    memcpy(&f, &sym, sizeof f); /* POSIX: a data pointer to a function */
    atomic_store(&real, f);
  }
  return f;
}

static long long ms_of(const struct timespec* ts) {
  return (long long)ts->tv_sec * 1000LL + ts->tv_nsec / 1000000L;
}

int clock_gettime(clockid_t id, struct timespec* ts) {
  static atomic_llong first_ms = -1;
  clock_gettime_fn real = real_clock_gettime();
  if (real == NULL) {
    errno = ENOSYS;
    return -1;
  }
  const char* which = getenv("CLOCK_FAIL");
  const clockid_t target = which != NULL && strcmp(which, "realtime") == 0 ? CLOCK_REALTIME
                                                                           : CLOCK_MONOTONIC;
  const char* after = getenv("CLOCK_FAIL_AFTER_MS");
  const long long after_ms = after != NULL ? atoll(after) : 0LL;
  struct timespec mono;
  if (real(CLOCK_MONOTONIC, &mono) != 0) {
    return -1;
  }
  long long expected = -1;
  (void)atomic_compare_exchange_strong(&first_ms, &expected, ms_of(&mono));
  if (which != NULL && id == target && ms_of(&mono) - atomic_load(&first_ms) >= after_ms) {
    errno = EINVAL;
    return -1;
  }
  return real(id, ts);
}
