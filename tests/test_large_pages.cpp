#include "internal/large_pages.hpp"

#include <gtest/gtest.h>
#include <cstdint>
#include <numeric>

using namespace entrap;

TEST(LargePages, SmallAndLargeBlocksHoldWhatIsWritten) {
  // Either side of the threshold, and far above it (several 2 MB pages).
  for (const std::size_t bytes : {std::size_t{1}, std::size_t{4096}, large_pages_from - 1, large_pages_from, large_pages_from + 1,
                                  std::size_t{5} << 20, (std::size_t{9} << 20) + 3}) {
    auto* p = static_cast<unsigned char*>(large_allocate(bytes));
    ASSERT_NE(p, nullptr) << bytes;
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(p) % alignof(std::max_align_t), 0u) << bytes;
    // The large ones start on a 2 MB boundary.
    if (bytes >= large_pages_from) EXPECT_EQ(reinterpret_cast<std::uintptr_t>(p) % (std::size_t{2} << 20), 0u) << bytes;
    for (std::size_t i = 0; i < bytes; i += 997) p[i] = static_cast<unsigned char>(i);
    p[bytes - 1] = 7;
    for (std::size_t i = 0; i + 1 < bytes; i += 997) ASSERT_EQ(p[i], static_cast<unsigned char>(i)) << bytes;
    EXPECT_EQ(p[bytes - 1], 7) << bytes;
    large_free(p, bytes);
  }
  large_free(nullptr, 0);
  large_free(nullptr, large_pages_from);
}

TEST(LargePages, VectorsGrowShrinkSwapAndCopyAcrossTheThreshold) {
  LargeVector<std::int32_t> a, b;
  for (const std::size_t n : {std::size_t{10}, large_pages_from / 4 + 1, std::size_t{3}, large_pages_from, std::size_t{0}, std::size_t{1} << 21}) {
    a.resize(n);
    std::iota(a.begin(), a.end(), 0);
    b = a;
    a.swap(b);
    ASSERT_EQ(a.size(), n);
    for (std::size_t i = 0; i < n; i += 4099) ASSERT_EQ(a[i], static_cast<std::int32_t>(i));
    a.shrink_to_fit();
  }
  const std::vector<std::int32_t> plain(1000, 5);
  a.assign(plain.begin(), plain.end());
  EXPECT_EQ(a.size(), 1000u);
  EXPECT_EQ(a[999], 5);
}
