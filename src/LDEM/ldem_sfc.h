/* -*- c++ -*- ----------------------------------------------------------
   LDEM - grain-based DEM for transversely isotropic rock (a LAMMPS package)

   Space-filling-curve keys for the spatial sort of the grains.

   hilbert_key(x, y, z, bits): the position of cell (x, y, z) of a
   2^bits x 2^bits x 2^bits grid along the 3D Hilbert curve (0 ... 8^bits - 1).
   Consecutive keys are face neighbours, so atoms stored in key order keep
   their bonded neighbours close in memory in all three directions, not
   only along x as LAMMPS' row-major bin order does.

   Algorithm: J. Skilling, "Programming the Hilbert curve", AIP Conference
   Proceedings 707, 381-387 (2004): the axes are turned into the "transposed"
   Hilbert index by Gray-code and exchange operations, whose bits are then
   interleaved (most significant first).  No tables, no recursion; bits <= 21
   (a 63-bit key).
------------------------------------------------------------------------- */

#ifndef LDEM_SFC_H
#define LDEM_SFC_H

#include <cstdint>

namespace LDEM {

inline constexpr int HILBERT_MAX_BITS = 21;

inline uint64_t hilbert_key(uint32_t x, uint32_t y, uint32_t z, int bits)
{
  if (bits <= 0) return 0;
  uint32_t X[3] = {x, y, z};
  const uint32_t M = 1u << (bits - 1);

  // inverse undo of the excess work (Skilling's AxestoTranspose)
  for (uint32_t Q = M; Q > 1; Q >>= 1) {
    const uint32_t P = Q - 1;
    for (int i = 0; i < 3; i++) {
      if (X[i] & Q) {
        X[0] ^= P;
      } else {
        const uint32_t t = (X[0] ^ X[i]) & P;
        X[0] ^= t;
        X[i] ^= t;
      }
    }
  }
  // Gray encode
  for (int i = 1; i < 3; i++) X[i] ^= X[i - 1];
  uint32_t t = 0;
  for (uint32_t Q = M; Q > 1; Q >>= 1)
    if (X[2] & Q) t ^= Q - 1;
  for (int i = 0; i < 3; i++) X[i] ^= t;

  // interleave the transposed index, most significant bit first
  uint64_t key = 0;
  for (int b = bits - 1; b >= 0; b--)
    for (int i = 0; i < 3; i++) key = (key << 1) | ((X[i] >> b) & 1u);
  return key;
}

}    // namespace LDEM

#endif
