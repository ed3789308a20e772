// decode_kernel_loops.h, compiled for x86-64-v4 with the kernel's own
// options. Like the kernel it calls no out-of-line library function, so that
// nothing compiled here for AVX-512 can stand in for a generic copy at link
// time.
#define POLESCAN_DECODE_ISA bench_avx512
#define POLESCAN_DECODE_LOOPS_ONLY
#include "polescan/decode/internal/space_code_tile.inl"

#include "decode_kernel_loops.h"

namespace polescan::decode_bench {

using space_code_detail::bench_avx512::FitRowArgs;
using space_code_detail::bench_avx512::SweepArgs;

long FitMomentsRows(const FitLoopData& d) {
  long blocks = 0;
  for (int y = 0; y < d.rows; ++y) {
    const std::size_t base = std::size_t(y + d.pad) * std::size_t(d.pitch) + std::size_t(d.pad);
    const FitRowArgs args{d.words + base, true, 0.0f, 1.0f, 1024, d.reference, d.edge_t + base, d.edge_c + base,
                          std::ptrdiff_t(d.pitch), 0, 0, d.cols, 1.0f, 2.5f, d.mean_square, d.alpha, d.flags};
    blocks += space_code_detail::bench_avx512::FitMomentsAvx512<3>(args, 0, d.cols) / 16;
  }
  return blocks;
}

long SweepPairRows(const SweepLoopData& d) {
  const std::size_t plane = std::size_t(d.rows) * std::size_t(d.cols);
  const std::size_t next = 1;  // the next pixel along the row
  const int tracked = d.cols - 1;
  // The planes as DecodeTileImpl lays them out: code, trusted and full-swing
  // bits (low, high), changes (low, high), both magnitudes, the three bounds.
  auto row_plane = [&](int index) { return d.planes + std::size_t(index) * std::size_t(d.cols); };
  long blocks = 0;
  for (int y = 0; y + 1 < d.rows; ++y) {
    for (int pair = 0; pair < 5; ++pair) {
      const std::uint8_t* frame = d.stack + std::size_t(y) * std::size_t(d.cols);
      auto at = [&](int k) { return frame + std::size_t((4 * pair + k) % d.frames) * plane; };
      const bool high = pair == 4;
      const SweepArgs args{at(0), at(1), at(2), at(3), next, row_plane(10), row_plane(11), row_plane(12),
                           row_plane(high ? 1 : 0), row_plane(high ? 3 : 2), row_plane(high ? 5 : 4),
                           row_plane(high ? 7 : 6), row_plane(6), row_plane(8), row_plane(9),
                           std::uint8_t(1u << (2 * pair % 8)), std::uint8_t(2u << (2 * pair % 8)),
                           std::uint8_t(pair == 0 || high ? 0 : 0xff), std::uint8_t(pair == 0 ? 0 : 0xff), true};
      if (high) {
        space_code_detail::bench_avx512::SweepPairAvx512<true>(args, tracked);
      } else {
        space_code_detail::bench_avx512::SweepPairAvx512<false>(args, tracked);
      }
      blocks += (tracked + 63) / 64;
    }
  }
  return blocks;
}

}  // namespace polescan::decode_bench
