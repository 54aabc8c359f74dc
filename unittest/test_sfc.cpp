// GoogleTest: the Hilbert key of the spatial sort (ldem_sfc.h)
#include "ldem_sfc.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <vector>

using LDEM::hilbert_key;

// every cell of a 2^b grid gets its own key in [0, 8^b), and cells with
// consecutive keys are face neighbours (Manhattan distance 1): the curve
// is continuous and visits every cell once
TEST(HilbertKey, BijectiveAndContinuousOnSmallGrids)
{
  for (int bits = 1; bits <= 5; bits++) {
    const uint32_t n = 1u << bits;
    const uint64_t ncell = uint64_t(n) * n * n;
    std::vector<int> cell(ncell, -1);
    for (uint32_t x = 0; x < n; x++)
      for (uint32_t y = 0; y < n; y++)
        for (uint32_t z = 0; z < n; z++) {
          const uint64_t k = hilbert_key(x, y, z, bits);
          ASSERT_LT(k, ncell) << "bits " << bits;
          ASSERT_EQ(cell[k], -1) << "two cells share key " << k << " (bits " << bits << ")";
          cell[k] = int((x * n + y) * n + z);
        }
    for (uint64_t k = 1; k < ncell; k++) {
      const int a = cell[k - 1], b = cell[k];
      const int dx = std::abs(a / int(n * n) - b / int(n * n));
      const int dy = std::abs((a / int(n)) % int(n) - (b / int(n)) % int(n));
      const int dz = std::abs(a % int(n) - b % int(n));
      ASSERT_EQ(dx + dy + dz, 1) << "keys " << k - 1 << " and " << k << " are not neighbours";
    }
  }
}

// the curve of a 2^(b+1) grid visits each octant (a 2^b block) in one
// stretch of 8^b keys: the locality that makes it a good memory order
TEST(HilbertKey, OctantsAreContiguous)
{
  const int bits = 4;
  const uint32_t n = 1u << bits, h = n / 2;
  const uint64_t block = uint64_t(h) * h * h;
  for (uint32_t x = 0; x < n; x++)
    for (uint32_t y = 0; y < n; y++)
      for (uint32_t z = 0; z < n; z++) {
        const uint64_t k = hilbert_key(x, y, z, bits);
        const uint64_t k0 = hilbert_key(x / h * h, y / h * h, z / h * h, bits) / block;
        ASSERT_EQ(k / block, k0);
      }
}

// the largest grid fits the 63-bit key
TEST(HilbertKey, LargestGridStaysBelow63Bits)
{
  const int bits = LDEM::HILBERT_MAX_BITS;
  const uint32_t m = (1u << bits) - 1;
  for (uint32_t x : {0u, m})
    for (uint32_t y : {0u, m})
      for (uint32_t z : {0u, m}) EXPECT_LT(hilbert_key(x, y, z, bits), uint64_t(1) << 63);
  EXPECT_EQ(hilbert_key(0, 0, 0, bits), 0u);
}
