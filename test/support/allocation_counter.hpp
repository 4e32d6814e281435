// Counts every operator new of the process (plugins included: they resolve operator new to
// this definition), so a test can prove that a piece of code does not allocate. Include it
// in exactly one file of a test executable: it replaces the global operator new/delete.
#pragma once

#include <atomic>
#include <cstdlib>
#include <new>

namespace foothold::test {
inline std::atomic<bool> count_allocations{false};
inline std::atomic<long> allocations{0};
}  // namespace foothold::test

void* operator new(std::size_t size) {
  if (foothold::test::count_allocations.load(std::memory_order_relaxed))
    ++foothold::test::allocations;
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
