// Test support: counts heap allocations. Replaces malloc and its family (operator new uses
// them too) for the whole binary, so include this header in exactly one file of a test binary,
// and never in a sanitizer build (AddressSanitizer replaces malloc itself).
#pragma once

#include <atomic>
#include <cstddef>
#include <functional>
#include <malloc.h>

extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
void __libc_free(void*);
}

namespace strapdown::testing {
inline std::atomic<bool> g_counting{false};
inline std::atomic<long> g_allocations{0};
inline void count_allocation() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
// Runs `loop` and returns how many allocations it made.
inline long allocations_during(const std::function<void()>& loop) {
  g_allocations = 0;
  g_counting = true;
  loop();
  g_counting = false;
  return g_allocations.load();
}
}  // namespace strapdown::testing

extern "C" {
void* malloc(size_t n) {
  strapdown::testing::count_allocation();
  return __libc_malloc(n);
}
void* calloc(size_t n, size_t m) {
  strapdown::testing::count_allocation();
  return __libc_calloc(n, m);
}
void* realloc(void* p, size_t n) {
  strapdown::testing::count_allocation();
  return __libc_realloc(p, n);
}
void* aligned_alloc(size_t a, size_t n) {
  strapdown::testing::count_allocation();
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, size_t a, size_t n) {
  strapdown::testing::count_allocation();
  *out = __libc_memalign(a, n);
  return *out ? 0 : 12;
}
void* memalign(size_t a, size_t n) {
  strapdown::testing::count_allocation();
  return __libc_memalign(a, n);
}
void free(void* p) { __libc_free(p); }
}
