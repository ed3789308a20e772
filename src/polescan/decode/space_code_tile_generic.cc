// The decoder's per-tile kernel for the generic instruction set (see space_code_tile.inl).
#define POLESCAN_DECODE_ISA generic
#include "polescan/decode/internal/space_code_tile.inl"
