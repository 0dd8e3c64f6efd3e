// Memory for the large per-agent arrays: in 2 MB pages where the system
// offers them on request (Linux transparent huge pages, "madvise" mode), so
// that a new array of millions of bytes faults in 512 times fewer pages. On
// a virtual machine a 4 KB page fault costs about 15 us: the indicators'
// first step at 100,000 agents touched about 11 MB of new arrays (by a
// count of their sizes) and took about 50 ms
// (docs/journal/performance.md, "Whole runs").
#pragma once

#include "entrap/export.hpp"

#include <cstddef>
#include <vector>

ENTRAP_PUBLIC_BEGIN

namespace entrap {

// Below this many bytes the usual allocator serves (bytes).
inline constexpr std::size_t large_pages_from = std::size_t{1} << 20;

// `bytes` of memory aligned for any type: from operator new below
// large_pages_from, else 2 MB aligned, a whole number of 2 MB pages, asked
// for as huge pages (madvise; where that is refused, or off Linux, the
// usual pages). Throws std::bad_alloc.
void* large_allocate(std::size_t bytes);
// Frees what large_allocate(bytes) returned (the same `bytes`).
void large_free(void* p, std::size_t bytes) noexcept;

// An allocator over large_allocate, for std::vector.
template <class T>
struct LargePages {
  using value_type = T;
  LargePages() = default;
  template <class U>
  LargePages(const LargePages<U>&) noexcept {}
  T* allocate(std::size_t n) { return static_cast<T*>(large_allocate(n * sizeof(T))); }
  void deallocate(T* p, std::size_t n) noexcept { large_free(p, n * sizeof(T)); }
  template <class U>
  bool operator==(const LargePages<U>&) const noexcept {
    return true;
  }
};
template <class T>
using LargeVector = std::vector<T, LargePages<T>>;

}  // namespace entrap

ENTRAP_PUBLIC_END
