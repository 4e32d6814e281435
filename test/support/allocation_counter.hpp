// Counts every heap allocation of the process while `count_allocations` is set: operator new
// (aligned too), malloc, calloc, realloc, aligned_alloc and posix_memalign, plugins included
// (they resolve these to the definitions here; Eigen allocates with malloc), so a test can
// prove that a piece of code does not allocate. Process-wide: another thread allocating
// while counting is on counts too. Not for sanitizer builds (their allocator must own every
// block). Include it in exactly one file of a test executable.
#pragma once

#include <pthread.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <new>

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* block, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
}

namespace foothold::test {
inline std::atomic<bool> count_allocations{false};
inline std::atomic<long> allocations{0};
/// When set, only this thread's allocations count (a test of one thread's code while a
/// helper thread, such as the recorder's writer, allocates on its own).
inline std::atomic<pthread_t> count_only_thread{0};
inline void count_one() {
  if (!count_allocations.load(std::memory_order_relaxed)) return;
  const pthread_t only = count_only_thread.load(std::memory_order_relaxed);
  if (only != 0 && !pthread_equal(only, pthread_self())) return;
  ++allocations;
}
}  // namespace foothold::test

extern "C" {
void* malloc(std::size_t size) noexcept {
  foothold::test::count_one();
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) noexcept {
  foothold::test::count_one();
  return __libc_calloc(count, size);
}
void* realloc(void* block, std::size_t size) noexcept {
  foothold::test::count_one();
  return __libc_realloc(block, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  foothold::test::count_one();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** block, std::size_t alignment, std::size_t size) noexcept {
  foothold::test::count_one();
  if (alignment % sizeof(void*) != 0 || (alignment & (alignment - 1)) != 0) return EINVAL;
  *block = __libc_memalign(alignment, size);
  return *block ? 0 : ENOMEM;
}
}

void* operator new(std::size_t size) {
  foothold::test::count_one();
  if (void* p = __libc_malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t size, std::align_val_t alignment) {
  foothold::test::count_one();
  if (void* p = __libc_memalign(static_cast<std::size_t>(alignment), size ? size : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
