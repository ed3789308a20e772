// The decoder's per-tile kernel for the avx2 instruction set (see space_code_tile.inl).
#define POLESCAN_DECODE_ISA avx2
#include "polescan/decode/internal/space_code_tile.inl"
