// LD_PRELOAD allocation counter for the real binary on the real bus: counts every malloc-family
// call of the whole process and writes the total to $STRAPDOWN_ALLOC_COUNT_FILE at exit. Two runs
// that differ only in duration must give the same total: start-up and shutdown allocate, the
// steady-state loop does not (a per-frame allocation would add ~100 per second of difference).
#include <atomic>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <fcntl.h>
#include <unistd.h>

extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
void __libc_free(void*);
}

namespace {
std::atomic<long> g_allocations{0};
void count() { g_allocations.fetch_add(1, std::memory_order_relaxed); }

__attribute__((destructor)) void report() {
  const char* path = std::getenv("STRAPDOWN_ALLOC_COUNT_FILE");
  if (path == nullptr) return;
  char text[32];
  const int n = std::snprintf(text, sizeof text, "%ld\n", g_allocations.load());
  const int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) return;
  if (write(fd, text, static_cast<size_t>(n)) != n) {
    // nothing more to do at exit
  }
  close(fd);
}
}  // namespace

extern "C" {
void* malloc(size_t n) {
  count();
  return __libc_malloc(n);
}
void* calloc(size_t n, size_t m) {
  count();
  return __libc_calloc(n, m);
}
void* realloc(void* p, size_t n) {
  count();
  return __libc_realloc(p, n);
}
void* aligned_alloc(size_t a, size_t n) {
  count();
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, size_t a, size_t n) {
  count();
  *out = __libc_memalign(a, n);
  return *out ? 0 : 12;
}
void* memalign(size_t a, size_t n) {
  count();
  return __libc_memalign(a, n);
}
void free(void* p) { __libc_free(p); }
}
