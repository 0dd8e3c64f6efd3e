#include "internal/large_pages.hpp"

#include <cstdlib>
#include <new>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace entrap {

namespace {
constexpr std::size_t huge_page = std::size_t{2} << 20;
std::size_t whole_pages(std::size_t bytes) { return (bytes + huge_page - 1) / huge_page * huge_page; }
}  // namespace

void* large_allocate(std::size_t bytes) {
  if (bytes < large_pages_from) return ::operator new(bytes);
  const std::size_t size = whole_pages(bytes);
  void* p = std::aligned_alloc(huge_page, size);
  if (!p) throw std::bad_alloc();
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  // (A request: refused, the pages are the usual ones.)
  madvise(p, size, MADV_HUGEPAGE);
#endif
  return p;
}

void large_free(void* p, std::size_t bytes) noexcept {
  if (!p) return;
  if (bytes < large_pages_from)
    ::operator delete(p);
  else
    std::free(p);
}

}  // namespace entrap
