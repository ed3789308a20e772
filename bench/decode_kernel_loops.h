// The AVX-512 tile kernel's two hottest loops on their own (FitMomentsAvx512
// and SweepPairAvx512, src/polescan/decode/space_code_tile_intrinsics.inl),
// for the decode benchmark: what each costs per block with its data in L1,
// L2, L3 or memory, without the rest of a decode around it, whose run-to-run
// noise hides a few percent. Call them only where
// __builtin_cpu_supports("x86-64-v4") holds.
#pragma once

#include <cstddef>
#include <cstdint>

namespace polescan::decode_bench {

// Edges of one coded axis scanned along columns, as the tile buffers hold
// them: rows x pitch floats each (edge_t: the crossing in [0, 1] or -1, edge_c:
// its projector coordinate), with `pad` rows and columns of padding around
// the rows x cols interior; words: the code words, same layout.
struct FitLoopData {
  const float *edge_t, *edge_c;
  const std::uint16_t* words;
  int rows, cols, pitch, pad;
  float *reference, *mean_square, *alpha;  // one row each (cols)
  std::int32_t* flags;
};

// The moments loop (window 3) over every interior row; returns the 16-pixel blocks fitted.
long FitMomentsRows(const FitLoopData& data);

// An 8-bit stack of `frames` frames of rows x cols, and a row's 13 byte planes.
struct SweepLoopData {
  const std::uint8_t* stack;
  int frames, rows, cols;
  std::uint8_t* planes;  // 13 x cols
};

// Five pairs of bits (one 10-bit axis, scanned along rows) swept over every
// row but the last; returns the 64-pixel pair blocks swept.
long SweepPairRows(const SweepLoopData& data);

}  // namespace polescan::decode_bench
