#include "support/heap_bytes.hpp"

#include <malloc.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <new>

namespace {
std::atomic<std::size_t> g_live{0}, g_peak{0};

void* counted(void* p) {
  if (p == nullptr) throw std::bad_alloc();
  const std::size_t size = malloc_usable_size(p);
  const std::size_t live = g_live.fetch_add(size, std::memory_order_relaxed) + size;
  std::size_t peak = g_peak.load(std::memory_order_relaxed);
  while (live > peak && !g_peak.compare_exchange_weak(peak, live, std::memory_order_relaxed)) {
  }
  return p;
}
void uncount(void* p) noexcept {
  if (p != nullptr) g_live.fetch_sub(malloc_usable_size(p), std::memory_order_relaxed);
}
void* aligned(std::size_t n, std::align_val_t a) {
  const auto align = static_cast<std::size_t>(a);
  return counted(std::aligned_alloc(align, (std::max<std::size_t>(n, 1) + align - 1) / align * align));
}
}  // namespace

void* operator new(std::size_t n) { return counted(std::malloc(n == 0 ? 1 : n)); }
void* operator new[](std::size_t n) { return counted(std::malloc(n == 0 ? 1 : n)); }
void* operator new(std::size_t n, std::align_val_t a) { return aligned(n, a); }
void* operator new[](std::size_t n, std::align_val_t a) { return aligned(n, a); }
void operator delete(void* p) noexcept { uncount(p), std::free(p); }
void operator delete(void* p, std::size_t) noexcept { uncount(p), std::free(p); }
void operator delete[](void* p) noexcept { uncount(p), std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { uncount(p), std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { uncount(p), std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { uncount(p), std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { uncount(p), std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { uncount(p), std::free(p); }

namespace qservo::test {

std::size_t live_heap_bytes() noexcept { return g_live.load(); }
void reset_peak_heap_bytes() noexcept { g_peak = g_live.load(); }
std::size_t peak_heap_bytes() noexcept { return g_peak.load(); }

}  // namespace qservo::test
