/**
 * @file counting_malloc.hpp
 * @brief Counts heap allocations by interposing the C allocator (which also
 * catches operator new and allocations inside libccd), for the no-heap test
 * and the worst-case benchmark. Defines malloc, calloc, realloc and
 * aligned_alloc: include it in exactly one translation unit of a program,
 * and not in a build whose sanitizer owns the allocator.
 */
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>

// Atomics, not plain globals: the compiler may assume that operator new
// neither reads nor writes the program's variables, and would then drop a
// store to a plain flag around an allocation (the control allocation of
// test_no_heap went uncounted that way).
namespace alloccount {
/// Allocations are counted while this is true.
inline std::atomic<bool> counting{false};
/// Allocations counted so far.
inline std::atomic<std::uint64_t> allocations{0U};

inline void note() {
  if (counting.load(std::memory_order_relaxed)) {
    allocations.fetch_add(1U, std::memory_order_relaxed);
  }
}
}  // namespace alloccount

// glibc's own entry points, so that the interposers below can forward.
extern "C" void* __libc_malloc(std::size_t);
extern "C" void* __libc_calloc(std::size_t, std::size_t);
extern "C" void* __libc_realloc(void*, std::size_t);
extern "C" void* __libc_memalign(std::size_t, std::size_t);

extern "C" void* malloc(std::size_t n) {
  alloccount::note();
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t n, std::size_t size) {
  alloccount::note();
  return __libc_calloc(n, size);
}
extern "C" void* realloc(void* p, std::size_t n) {
  alloccount::note();
  return __libc_realloc(p, n);
}
extern "C" void* aligned_alloc(std::size_t alignment, std::size_t n) {
  alloccount::note();
  return __libc_memalign(alignment, n);
}
