#include "rover/core/chunked_grid.h"

namespace rover {

uint32_t DilateMask(const ChunkMask& src, int k, const std::array<ChunkMask*, 9>& targets) {
  const int side = static_cast<int>(kChunkSide);
  uint32_t touched = 0;
  for (int r = 0; r < side; ++r) {
    if (src.rows[r] == 0) continue;
    // Three chunks side by side in one word: bits 0-15 the west chunk, 16-31 the centre,
    // 32-47 the east one.
    const uint64_t wide = static_cast<uint64_t>(src.rows[r]) << side;
    uint64_t grown = wide;
    for (int s = 1; s <= k; ++s) grown |= (wide << s) | (wide >> s);
    for (int t = r - k; t <= r + k; ++t) {
      const int dy = t < 0 ? -1 : (t >= side ? 1 : 0);
      const int row = t - dy * side;
      for (int dx = -1; dx <= 1; ++dx) {
        const auto bits = static_cast<uint16_t>((grown >> (side * (dx + 1))) & 0xFFFFu);
        const int slot = (dy + 1) * 3 + (dx + 1);
        if (bits == 0 || targets[slot] == nullptr) continue;
        targets[slot]->rows[row] |= bits;
        touched |= 1u << slot;
      }
    }
  }
  return touched;
}

}  // namespace rover
