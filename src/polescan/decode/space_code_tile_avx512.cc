// The decoder's per-tile kernel for the avx512 instruction set (see space_code_tile.inl).
#define POLESCAN_DECODE_ISA avx512
#include "polescan/decode/internal/space_code_tile.inl"
