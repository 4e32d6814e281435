// Counts every heap allocation of the process while `count_allocations` is set: operator new
// and malloc (Eigen allocates with malloc), plugins included (they resolve both to these
// definitions), so a test can prove that a piece of code does not allocate. Include it in
// exactly one file of a test executable: it replaces the global operator new/delete and malloc.
#pragma once

#include <atomic>
#include <cstdlib>
#include <new>

extern "C" void* __libc_malloc(std::size_t size);

namespace foothold::test {
inline std::atomic<bool> count_allocations{false};
inline std::atomic<long> allocations{0};
}  // namespace foothold::test

extern "C" void* malloc(std::size_t size) {
  if (foothold::test::count_allocations.load(std::memory_order_relaxed)) ++foothold::test::allocations;
  return __libc_malloc(size);
}
void* operator new(std::size_t size) {
  if (foothold::test::count_allocations.load(std::memory_order_relaxed)) ++foothold::test::allocations;
  if (void* p = __libc_malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
