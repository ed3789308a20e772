// Internal to the decoder, included by space_code_tile.inl inside its
// namespace: the hottest loops of the tile kernel in intrinsics, for the
// AVX-512 copy (x86-64-v4) and the AVX2 one (x86-64-v3). Each function does
// the same operations on the same values as the portable loop beside its call
// (in the passes of space_code_tile.inl), which runs the pixels left over and
// the baseline copy, so every copy gives the same bytes (decode/space_code
// compares them, on whole stacks and on a crop whose rows end in a partial
// block of every loop). Each returns the first pixel it left. The argument
// structs below serve both the intrinsics and the portable loops.

// The fit's tests (pass 3, FitTestsRow). wide: the second pass, which
// writes only the pixels the first left unreliable.
struct TestRowArgs {
  const std::uint16_t *word, *trusted, *strong;
  const std::uint8_t* pixel_mask;
  const std::int32_t* flags;
  const float *mean_square, *alpha;
  float offset_px, inverse_w, margin, max_mean_square;
  std::int32_t gray_mask, coarse_bits;
  std::uint8_t* axis_mask;
  float *coordinate, *residual;
};

// Pass 1's 8-bit sweep of one pair of bits (SweepBytePair in space_code_tile.inl).
struct SweepArgs {
  const std::uint8_t *pa, *qa, *pb, *qb;  // the pair's patterns and inverses at the row
  std::size_t next;                       // to the next pixel along the scan line
  const std::uint8_t *trust_bound, *bound_a, *bound_b;
  std::uint8_t *code8, *trust8, *full8, *change8, *cleared, *m0, *m1;
  std::uint8_t one_a, one_b, keep, keep_edge;
  bool use_b;
};

// The fit's first two loops (pass 3, FitMomentsRow: each pixel's plain
// decode, then the moments and the line; in intrinsics for AVX-512 only).
struct FitRowArgs {
  const std::uint16_t* word;  // the row's code words
  bool gray;                  // Gray code (else binary)
  float offset_px, w;
  std::int32_t possible;
  float* reference;           // out: each pixel's plain decode
  const float* edge_t;  // at the row's first pixel
  const float* edge_c;
  std::ptrdiff_t line_step;
  std::int32_t row_end_flag, first_inner, last_inner;
  float sign, max_coarse;
  float* mean_square;
  float* alpha;
  std::int32_t* flags;
};

#if defined(__AVX2__)
// (GCC 12 warns of the intrinsics headers' own undefined vector operands,
// a false positive: gcc.gnu.org/bugzilla/show_bug.cgi?id=105593.)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

#endif

#if defined(__AVX512F__)
// FitRowArgs's loops, 16 pixels at a time. Each edge's terms go in by masked
// adds (the count in integer lanes, exact as the float sum of ones is, off
// the float adders that bound this loop), the outer intervals in rolled
// loops. GCC's own vectorisation of the portable loop (unrolled, the
// weights converted from the masks and multiplied in, the sums' registers
// renamed through copies) makes the whole decode 4-6% slower.
template <int kWindow>
int FitMomentsAvx512(const FitRowArgs& a, int x_begin, int x_end) {
  const __m512 zero = _mm512_setzero_ps(), one = _mm512_set1_ps(1.0f);
  const __m512 abs_mask = _mm512_castsi512_ps(_mm512_set1_epi32(0x7fffffff));
  const __m512i lane = _mm512_set_epi32(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0);
  const __m512 sign = _mm512_set1_ps(a.sign), max_coarse = _mm512_set1_ps(a.max_coarse),
               min_coarse = _mm512_set1_ps(-a.max_coarse);
  const std::uint16_t* __restrict word = a.word;
  float* __restrict reference = a.reference;
  const bool gray = a.gray;
  const __m512 offset_px = _mm512_set1_ps(a.offset_px), w = _mm512_set1_ps(a.w), half = _mm512_set1_ps(0.5f);
  const __m512i possible = _mm512_set1_epi32(a.possible);
  const float* __restrict edge_t = a.edge_t;
  const float* __restrict edge_c = a.edge_c;
  float* __restrict mean_square = a.mean_square;
  float* __restrict alpha = a.alpha;
  std::int32_t* __restrict flags_row = a.flags;
  const std::ptrdiff_t line_step = a.line_step;
  const std::int32_t row_end_flag = a.row_end_flag, first_inner = a.first_inner, last_inner = a.last_inner;
  int x = x_begin;
  for (; x + 16 <= x_end; x += 16) {
    // The plain decode (the portable reference loop's values).
    const __m512i g = _mm512_cvtepu16_epi32(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(word + x)));
    __m512i binary = _mm512_xor_si512(g, _mm512_srli_epi32(g, 1));
    binary = _mm512_xor_si512(binary, _mm512_srli_epi32(binary, 2));
    binary = _mm512_xor_si512(binary, _mm512_srli_epi32(binary, 4));
    binary = _mm512_xor_si512(binary, _mm512_srli_epi32(binary, 8));
    const __m512i stripe = gray ? binary : g;
    const __m512 ref = _mm512_sub_ps(
        _mm512_add_ps(offset_px, _mm512_mul_ps(_mm512_add_ps(_mm512_cvtepi32_ps(stripe), half), w)), half);
    _mm512_storeu_ps(reference + x, ref);
    const __mmask16 impossible = _mm512_cmpge_epi32_mask(stripe, possible);
    __m512i count = _mm512_setzero_si512();
    __m512 sux = zero, svx = zero, suux = zero, suvx = zero, svvx = zero, near = _mm512_set1_ps(1e30f);
    __mmask16 before = 0, after = 0;
    const float* __restrict et = edge_t + x - kWindow * line_step;
    const float* __restrict ec = edge_c + x - kWindow * line_step;
    // Each edge's terms; returns whether the interval has one (u: its
    // position from the pixel).
    auto add_edge = [&](int j, __m512& u) {
      const int k = j + kWindow;
      const __m512 f = _mm512_loadu_ps(et + k * line_step);
      const __m512 c = _mm512_loadu_ps(ec + k * line_step);
      const __mmask16 has = _mm512_cmp_ps_mask(f, zero, _CMP_GE_OQ);
      u = _mm512_add_ps(_mm512_set1_ps(float(j)), f);
      const __m512 v = _mm512_sub_ps(c, ref);
      count = _mm512_mask_add_epi32(count, has, count, _mm512_set1_epi32(1));
      sux = _mm512_mask_add_ps(sux, has, sux, u);
      svx = _mm512_mask_add_ps(svx, has, svx, v);
      suux = _mm512_mask_add_ps(suux, has, suux, _mm512_mul_ps(u, u));
      suvx = _mm512_mask_add_ps(suvx, has, suvx, _mm512_mul_ps(u, v));
      svvx = _mm512_mask_add_ps(svvx, has, svvx, _mm512_mul_ps(v, v));
      return has;
    };
    auto near_edge = [&](__mmask16 has, __m512 u) {
      near = _mm512_mask_min_ps(near, has, near, _mm512_and_ps(u, abs_mask));
    };
    // The intervals in order of j, the outer ones in rolled loops (unrolled,
    // GCC renames the merge-masked sums' registers through copies). With f
    // in [0, 1], an edge of j < 0 lies before the pixel (u <= 0), one of
    // j >= 0 after it, and only j = -1 and 0 can lie on both sides (at
    // f = 1 and 0); |u| <= 1 only for j = -2..1 (near is read only as
    // near <= 1).
    __m512 u;
    _Pragma("GCC unroll 1") for (int j = -kWindow; j < -2; ++j) before = __mmask16(before | add_edge(j, u));
    if constexpr (kWindow >= 2) {
      const __mmask16 has = add_edge(-2, u);
      before = __mmask16(before | has);
      near_edge(has, u);
    }
    {
      const __mmask16 has = add_edge(-1, u);
      before = __mmask16(before | has);
      after = __mmask16(after | _mm512_mask_cmp_ps_mask(has, u, zero, _CMP_GE_OQ));
      near_edge(has, u);
    }
    {
      const __mmask16 has = add_edge(0, u);
      after = __mmask16(after | has);
      before = __mmask16(before | _mm512_mask_cmp_ps_mask(has, u, zero, _CMP_LE_OQ));
      near_edge(has, u);
    }
    if constexpr (kWindow >= 2) {
      const __mmask16 has = add_edge(1, u);
      after = __mmask16(after | has);
      near_edge(has, u);
    }
    _Pragma("GCC unroll 1") for (int j = 2; j < kWindow; ++j) after = __mmask16(after | add_edge(j, u));
    const __m512 mx = _mm512_cvtepi32_ps(count);
    const __m512i index = _mm512_add_epi32(_mm512_set1_epi32(x), lane);
    const __mmask16 line_end = __mmask16(
        (row_end_flag ? 0xffff : 0) | _mm512_cmplt_epi32_mask(index, _mm512_set1_epi32(first_inner)) |
        _mm512_cmpge_epi32_mask(index, _mm512_set1_epi32(last_inner)));
    const __mmask16 enough = _mm512_cmp_ps_mask(mx, _mm512_set1_ps(2.0f), _CMP_GE_OQ);
    const __mmask16 bracketed = __mmask16(
        enough & ((before & after) | (line_end & _mm512_cmp_ps_mask(near, one, _CMP_LE_OQ))));
    const __m512 det = _mm512_sub_ps(_mm512_mul_ps(mx, suux), _mm512_mul_ps(sux, sux));
    const __mmask16 solvable = _mm512_cmp_ps_mask(det, _mm512_set1_ps(1e-6f), _CMP_GT_OQ);
    const __m512 safe_det = _mm512_mask_blend_ps(solvable, one, det);
    const __m512 beta = _mm512_maskz_div_ps(
        solvable, _mm512_sub_ps(_mm512_mul_ps(mx, suvx), _mm512_mul_ps(sux, svx)), safe_det);
    const __m512 inverse_m =
        _mm512_div_ps(one, _mm512_mask_blend_ps(_mm512_cmp_ps_mask(mx, one, _CMP_GT_OQ), one, mx));
    const __m512 alpha_rel = _mm512_mul_ps(_mm512_sub_ps(svx, _mm512_mul_ps(beta, sux)), inverse_m);
    const __m512 raw_square = _mm512_mul_ps(
        _mm512_sub_ps(_mm512_sub_ps(svvx, _mm512_mul_ps(alpha_rel, svx)), _mm512_mul_ps(beta, suvx)), inverse_m);
    _mm512_storeu_ps(mean_square + x,
                     _mm512_maskz_mov_ps(_mm512_cmp_ps_mask(raw_square, zero, _CMP_GT_OQ), raw_square));
    _mm512_storeu_ps(alpha + x, _mm512_add_ps(ref, alpha_rel));
    const __mmask16 shape_ok = __mmask16(_mm512_cmp_ps_mask(_mm512_mul_ps(beta, sign), zero, _CMP_GT_OQ) &
                                         _mm512_cmp_ps_mask(alpha_rel, max_coarse, _CMP_LE_OQ) &
                                         _mm512_cmp_ps_mask(alpha_rel, min_coarse, _CMP_GE_OQ));
    const __mmask16 over_three = _mm512_cmp_ps_mask(mx, _mm512_set1_ps(3.0f), _CMP_GT_OQ);
    __m512i flags = _mm512_maskz_mov_epi32(impossible, _mm512_set1_epi32(8));
    flags = _mm512_mask_or_epi32(flags, bracketed, flags, _mm512_set1_epi32(1));
    flags = _mm512_mask_or_epi32(flags, shape_ok, flags, _mm512_set1_epi32(2));
    flags = _mm512_mask_or_epi32(flags, over_three, flags, _mm512_set1_epi32(4));
    _mm512_storeu_si512(flags_row + x, flags);
  }
  return x;
}

// TestRowArgs's loop, 16 pixels in 32-bit lanes (GCC's vectorisation of the
// portable loop runs at the 8-bit masks' 64 lanes, four vectors per 32-bit
// value, and spills).
template <bool kWide>
int FitTestsAvx512(const TestRowArgs& a, int x_begin, int x_end) {
  const std::uint16_t *__restrict word = a.word, *__restrict trusted = a.trusted, *__restrict strong = a.strong;
  const std::uint8_t* __restrict pixel_mask = a.pixel_mask;
  const std::int32_t* __restrict flags_row = a.flags;
  const float *__restrict mean_square_row = a.mean_square, *__restrict alpha_row = a.alpha;
  std::uint8_t* __restrict axis_mask = a.axis_mask;
  float *__restrict coordinate = a.coordinate, *__restrict residual = a.residual;
  const __m512 half = _mm512_set1_ps(0.5f), offset_px = _mm512_set1_ps(a.offset_px),
               inverse_w = _mm512_set1_ps(a.inverse_w), lift = _mm512_set1_ps(65536.0f),
               margin = _mm512_set1_ps(a.margin), max_mean_square = _mm512_set1_ps(a.max_mean_square),
               nan = _mm512_set1_ps(kNaN);
  const __m512i ilift = _mm512_set1_epi32(65536), gray_mask = _mm512_set1_epi32(a.gray_mask),
                coarse_bits = _mm512_set1_epi32(a.coarse_bits), one = _mm512_set1_epi32(1),
                two = _mm512_set1_epi32(2), four = _mm512_set1_epi32(4), eight = _mm512_set1_epi32(8);
  // s -> its code word: s ^ (gray_mask & (s >> 1)) (ternary logic a ^ (b & c)).
  auto code_of = [&](__m512i s) { return _mm512_ternarylogic_epi32(s, gray_mask, _mm512_srai_epi32(s, 1), 0x78); };
  // int(v) - 65536, v's floor moved back (v is lifted by 65536).
  auto floor_of = [&](__m512 v) { return _mm512_sub_epi32(_mm512_cvttps_epi32(v), ilift); };
  int x = x_begin;
  for (; x + 16 <= x_end; x += 16) {
    const __m512i word_x = _mm512_cvtepu16_epi32(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(word + x)));
    const __m512i trusted_x =
        _mm512_cvtepu16_epi32(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(trusted + x)));
    const __m512i strong_x = _mm512_cvtepu16_epi32(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(strong + x)));
    const __m128i mask_bytes = _mm_loadu_si128(reinterpret_cast<const __m128i*>(pixel_mask + x));
    const __mmask16 masked = _mm_test_epi8_mask(mask_bytes, mask_bytes);
    const __m512i flags = _mm512_loadu_si512(flags_row + x);
    const __mmask16 bracketed = _mm512_test_epi32_mask(flags, one), shape_ok = _mm512_test_epi32_mask(flags, two),
                    over_three = _mm512_test_epi32_mask(flags, four), impossible = _mm512_test_epi32_mask(flags, eight);
    const __m512 mean_square = _mm512_loadu_ps(mean_square_row + x), alpha = _mm512_loadu_ps(alpha_row + x);
    const __m512 shifted = _mm512_add_ps(_mm512_mul_ps(_mm512_sub_ps(_mm512_add_ps(alpha, half), offset_px), inverse_w), lift);
    const __m512i word_lo = code_of(floor_of(_mm512_sub_ps(shifted, half)));
    const __m512i word_hi = code_of(floor_of(_mm512_add_ps(shifted, half)));
    // (trusted & (word_lo ^ word) & (word_hi ^ word)) == 0
    const __mmask16 bits_agree = _mm512_testn_epi32_mask(
        trusted_x, _mm512_and_si512(_mm512_xor_si512(word_lo, word_x), _mm512_xor_si512(word_hi, word_x)));
    const __m512i g_mid = code_of(floor_of(shifted));
    const __m512i g_before = code_of(floor_of(_mm512_sub_ps(shifted, margin)));
    const __m512i g_after = code_of(floor_of(_mm512_add_ps(shifted, margin)));
    // far_bits & ~strong != 0, far_bits = ~((g_before ^ g_mid) | (g_after ^ g_mid)) & coarse_bits
    const __m512i changed =
        _mm512_or_si512(_mm512_xor_si512(g_before, g_mid), _mm512_xor_si512(g_after, g_mid));
    const __mmask16 interfered = _mm512_test_epi32_mask(_mm512_andnot_si512(_mm512_or_si512(changed, strong_x), coarse_bits),
                                                        coarse_bits);
    const __mmask16 fit_ok = _mm512_cmp_ps_mask(mean_square, max_mean_square, _CMP_LE_OQ);
    const __mmask16 consistent = __mmask16(fit_ok & shape_ok & bits_agree);
    const __mmask16 refit = kWide ? __mmask16(0) : __mmask16(~fit_ok & over_three);
    __m512i reason = _mm512_mask_mov_epi32(_mm512_set1_epi32(kRangeInconsistent), consistent, _mm512_setzero_si512());
    reason = _mm512_mask_mov_epi32(reason, __mmask16(interfered & consistent), _mm512_set1_epi32(kRangeInterfered));
    reason = _mm512_mask_mov_epi32(reason, refit, _mm512_set1_epi32(255));
    reason = _mm512_mask_mov_epi32(reason, __mmask16(~bracketed), _mm512_set1_epi32(kRangeUnreliableBit));
    reason = _mm512_mask_mov_epi32(reason, impossible, _mm512_set1_epi32(kRangeImpossibleCode));
    reason = _mm512_mask_mov_epi32(reason, masked, _mm512_setzero_si512());
    const __mmask16 valid = __mmask16(~masked & ~impossible & bracketed & consistent & ~interfered);
    const __m512 new_coordinate = _mm512_mask_mov_ps(nan, valid, alpha);
    const __m512 new_residual = _mm512_mask_mov_ps(nan, valid, _mm512_sqrt_ps(mean_square));
    if constexpr (kWide) {
      // (The second pass keeps what the first decided.)
      const __m128i previous = _mm_loadu_si128(reinterpret_cast<const __m128i*>(axis_mask + x));
      const __mmask16 write = _mm_cmpeq_epi8_mask(previous, _mm_set1_epi8(char(kRangeUnreliableBit)));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(axis_mask + x),
                       _mm_mask_mov_epi8(previous, write, _mm512_cvtepi32_epi8(reason)));
      _mm512_mask_storeu_ps(coordinate + x, write, new_coordinate);
      _mm512_mask_storeu_ps(residual + x, write, new_residual);
    } else {
      _mm_storeu_si128(reinterpret_cast<__m128i*>(axis_mask + x), _mm512_cvtepi32_epi8(reason));
      _mm512_storeu_ps(coordinate + x, new_coordinate);
      _mm512_storeu_ps(residual + x, new_residual);
    }
  }
  return x;
}

// SweepArgs's loop, 64 pixels at a time; the row's last partial block under
// a mask, so that no pixel is left to the portable loop.
template <bool kHigh>
int SweepPairAvx512(const SweepArgs& a, int tracked) {
  const std::uint8_t *__restrict pa = a.pa, *__restrict qa = a.qa, *__restrict pb = a.pb, *__restrict qb = a.qb;
  const std::uint8_t *__restrict pna = a.pa + a.next, *__restrict qna = a.qa + a.next, *__restrict pnb = a.pb + a.next,
                     *__restrict qnb = a.qb + a.next;
  const std::uint8_t *__restrict trust_bound = a.trust_bound, *__restrict bound_a = a.bound_a,
                     *__restrict bound_b = a.bound_b;
  std::uint8_t *__restrict code8 = a.code8, *__restrict trust8 = a.trust8, *__restrict full8 = a.full8,
               *__restrict change8 = a.change8, *__restrict cleared = a.cleared, *__restrict m0 = a.m0,
               *__restrict m1 = a.m1;
  const __m512i one_a = _mm512_set1_epi8(char(a.one_a)), one_b = _mm512_set1_epi8(char(a.one_b)),
                keep = _mm512_set1_epi8(char(a.keep)), keep_edge = _mm512_set1_epi8(char(a.keep_edge));
  const __mmask64 use_b = a.use_b ? ~__mmask64(0) : __mmask64(0);
  // plane = (plane & keep) | (bit a's mask ? one_a : 0) | (bit b's ? one_b : 0)
  auto merge = [&](__m512i plane, __mmask64 bit_a, __mmask64 bit_b) {
    return _mm512_ternarylogic_epi32(_mm512_and_si512(plane, keep), _mm512_maskz_mov_epi8(bit_a, one_a),
                                     _mm512_maskz_mov_epi8(bit_b, one_b), 0xFE);
  };
  auto magnitude = [](__m512i p, __m512i q) { return _mm512_sub_epi8(_mm512_max_epu8(p, q), _mm512_min_epu8(p, q)); };
  // The last block under a mask (loads and stores of the lanes beyond
  // `tracked` suppressed), so no pixel is left to the portable loop.
  for (int x = 0; x < tracked; x += 64) {
    const __mmask64 lanes = tracked - x >= 64 ? ~__mmask64(0) : (__mmask64(1) << (tracked - x)) - 1;
    auto load = [&](const std::uint8_t* p) { return _mm512_maskz_loadu_epi8(lanes, p); };
    auto store = [&](std::uint8_t* p, __m512i v) { _mm512_mask_storeu_epi8(p, lanes, v); };
    const __m512i va = load(pa + x), wa = load(qa + x), vb = load(pb + x), wb = load(qb + x);
    const __m512i vna = load(pna + x), wna = load(qna + x), vnb = load(pnb + x), wnb = load(qnb + x);
    const __mmask64 ga = _mm512_cmpgt_epu8_mask(va, wa), gb = _mm512_cmpgt_epu8_mask(vb, wb) & use_b;
    const __mmask64 gna = _mm512_cmpgt_epu8_mask(vna, wna), gnb = _mm512_cmpgt_epu8_mask(vnb, wnb) & use_b;
    const __m512i ma = magnitude(va, wa), mb = magnitude(vb, wb);
    const __m512i mna = magnitude(vna, wna), mnb = magnitude(vnb, wnb);
    store(code8 + x, merge(load(code8 + x), ga, gb));
    const __m512i tb = load(trust_bound + x);
    store(trust8 + x, merge(load(trust8 + x), _mm512_cmpge_epu8_mask(ma, tb), _mm512_cmpge_epu8_mask(mb, tb)));
    store(full8 + x, merge(load(full8 + x), _mm512_cmpge_epu8_mask(ma, load(bound_a + x)),
                           _mm512_cmpge_epu8_mask(mb, load(bound_b + x))));
    const __mmask64 ca = ga ^ gna, cb = gb ^ gnb;
    __m512i changed = _mm512_and_si512(load(change8 + x), keep);
    changed = _mm512_mask_mov_epi8(changed, ca, one_a);
    changed = _mm512_mask_mov_epi8(changed, cb, one_b);
    store(change8 + x, changed);
    if constexpr (kHigh) store(cleared + x, _mm512_mask_mov_epi8(load(cleared + x), ca | cb, _mm512_setzero_si512()));
    __m512i v0 = _mm512_and_si512(load(m0 + x), keep_edge), v1 = _mm512_and_si512(load(m1 + x), keep_edge);
    v0 = _mm512_mask_mov_epi8(_mm512_mask_mov_epi8(v0, ca, ma), cb, mb);
    v1 = _mm512_mask_mov_epi8(_mm512_mask_mov_epi8(v1, ca, mna), cb, mnb);
    store(m0 + x, v0);
    store(m1 + x, v1);
  }
  return tracked;
}
#endif

#if defined(__AVX2__) && !defined(__AVX512F__)
// TestRowArgs's loop, 8 pixels in 32-bit lanes, the masks as vectors (all
// ones or zero per lane). GCC's vectorisation of the portable loop runs at
// the 8-bit masks' 32 lanes, four vectors per 32-bit value, and spills.
template <bool kWide>
int FitTestsAvx2(const TestRowArgs& a, int x_begin, int x_end) {
  const std::uint16_t *__restrict word = a.word, *__restrict trusted = a.trusted, *__restrict strong = a.strong;
  const std::uint8_t* __restrict pixel_mask = a.pixel_mask;
  const std::int32_t* __restrict flags_row = a.flags;
  const float *__restrict mean_square_row = a.mean_square, *__restrict alpha_row = a.alpha;
  std::uint8_t* __restrict axis_mask = a.axis_mask;
  float *__restrict coordinate = a.coordinate, *__restrict residual = a.residual;
  const __m256 half = _mm256_set1_ps(0.5f), offset_px = _mm256_set1_ps(a.offset_px),
               inverse_w = _mm256_set1_ps(a.inverse_w), lift = _mm256_set1_ps(65536.0f),
               margin = _mm256_set1_ps(a.margin), max_mean_square = _mm256_set1_ps(a.max_mean_square),
               nan = _mm256_set1_ps(kNaN);
  const __m256i zero = _mm256_setzero_si256(), ilift = _mm256_set1_epi32(65536),
                gray_mask = _mm256_set1_epi32(a.gray_mask), coarse_bits = _mm256_set1_epi32(a.coarse_bits),
                one = _mm256_set1_epi32(1), two = _mm256_set1_epi32(2), four = _mm256_set1_epi32(4),
                eight = _mm256_set1_epi32(8);
  auto code_of = [&](__m256i s) {
    return _mm256_xor_si256(s, _mm256_and_si256(gray_mask, _mm256_srai_epi32(s, 1)));
  };
  auto floor_of = [&](__m256 v) { return _mm256_sub_epi32(_mm256_cvttps_epi32(v), ilift); };
  auto words = [](const std::uint16_t* p) {
    return _mm256_cvtepu16_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)));
  };
  auto has = [](__m256i v, __m256i bit) { return _mm256_cmpeq_epi32(_mm256_and_si256(v, bit), bit); };
  auto none = [&](__m256i v) { return _mm256_cmpeq_epi32(v, zero); };  // all ones where v == 0
  auto lanes = [](std::int32_t v) { return _mm256_set1_epi32(v); };
  int x = x_begin;
  for (; x + 8 <= x_end; x += 8) {
    const __m256i word_x = words(word + x), trusted_x = words(trusted + x), strong_x = words(strong + x);
    const __m256i unmasked =
        none(_mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(pixel_mask + x))));
    const __m256i flags = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(flags_row + x));
    const __m256i bracketed = has(flags, one), shape_ok = has(flags, two), over_three = has(flags, four),
                  impossible = has(flags, eight);
    const __m256 mean_square = _mm256_loadu_ps(mean_square_row + x), alpha = _mm256_loadu_ps(alpha_row + x);
    const __m256 shifted =
        _mm256_add_ps(_mm256_mul_ps(_mm256_sub_ps(_mm256_add_ps(alpha, half), offset_px), inverse_w), lift);
    const __m256i word_lo = code_of(floor_of(_mm256_sub_ps(shifted, half)));
    const __m256i word_hi = code_of(floor_of(_mm256_add_ps(shifted, half)));
    const __m256i bits_agree = none(_mm256_and_si256(
        trusted_x, _mm256_and_si256(_mm256_xor_si256(word_lo, word_x), _mm256_xor_si256(word_hi, word_x))));
    const __m256i g_mid = code_of(floor_of(shifted));
    const __m256i g_before = code_of(floor_of(_mm256_sub_ps(shifted, margin)));
    const __m256i g_after = code_of(floor_of(_mm256_add_ps(shifted, margin)));
    const __m256i changed = _mm256_or_si256(_mm256_xor_si256(g_before, g_mid), _mm256_xor_si256(g_after, g_mid));
    // Not interfered: no far coarse bit swings short.
    const __m256i calm = none(_mm256_andnot_si256(_mm256_or_si256(changed, strong_x), coarse_bits));
    const __m256i fit_ok = _mm256_castps_si256(_mm256_cmp_ps(mean_square, max_mean_square, _CMP_LE_OQ));
    const __m256i consistent = _mm256_and_si256(fit_ok, _mm256_and_si256(shape_ok, bits_agree));
    __m256i reason = _mm256_andnot_si256(consistent, lanes(kRangeInconsistent));
    reason = _mm256_blendv_epi8(reason, lanes(kRangeInterfered), _mm256_andnot_si256(calm, consistent));
    if constexpr (!kWide) reason = _mm256_blendv_epi8(reason, lanes(255), _mm256_andnot_si256(fit_ok, over_three));
    reason = _mm256_blendv_epi8(lanes(kRangeUnreliableBit), reason, bracketed);
    reason = _mm256_blendv_epi8(reason, lanes(kRangeImpossibleCode), impossible);
    reason = _mm256_and_si256(reason, unmasked);
    const __m256 valid = _mm256_castsi256_ps(_mm256_and_si256(
        unmasked, _mm256_andnot_si256(impossible, _mm256_and_si256(bracketed, _mm256_and_si256(consistent, calm)))));
    const __m256 new_coordinate = _mm256_blendv_ps(nan, alpha, valid);
    const __m256 new_residual = _mm256_blendv_ps(nan, _mm256_sqrt_ps(mean_square), valid);
    // The reasons (at most 255) as bytes, in pixel order.
    const __m256i words16 = _mm256_packus_epi32(reason, reason);
    const __m256i bytes16 = _mm256_packus_epi16(words16, words16);
    const __m128i bytes = _mm_unpacklo_epi32(_mm256_castsi256_si128(bytes16), _mm256_extracti128_si256(bytes16, 1));
    __m128i* const mask_out = reinterpret_cast<__m128i*>(axis_mask + x);
    if constexpr (kWide) {
      // (The second pass keeps what the first decided.)
      const __m128i previous = _mm_loadl_epi64(mask_out);
      const __m128i write = _mm_cmpeq_epi8(previous, _mm_set1_epi8(char(kRangeUnreliableBit)));
      _mm_storel_epi64(mask_out, _mm_blendv_epi8(previous, bytes, write));
      const __m256 write32 = _mm256_castsi256_ps(_mm256_cvtepi8_epi32(write));
      _mm256_storeu_ps(coordinate + x, _mm256_blendv_ps(_mm256_loadu_ps(coordinate + x), new_coordinate, write32));
      _mm256_storeu_ps(residual + x, _mm256_blendv_ps(_mm256_loadu_ps(residual + x), new_residual, write32));
    } else {
      _mm_storel_epi64(mask_out, bytes);
      _mm256_storeu_ps(coordinate + x, new_coordinate);
      _mm256_storeu_ps(residual + x, new_residual);
    }
  }
  return x;
}

// SweepArgs's loop, 32 pixels at a time. The unsigned compares come from
// saturated differences (p <= q where p -| q is 0). The row's last partial
// block overlaps the one before it: every update here is idempotent (a
// plane's new value keeps of its old one only what the same update would
// keep again), so that a pixel swept twice ends as if swept once, and no
// pixel is left to the portable loop. Rows shorter than a block are left to
// it whole.
template <bool kHigh>
int SweepPairAvx2(const SweepArgs& a, int tracked) {
  if (tracked < 32) return 0;
  const std::uint8_t *__restrict pa = a.pa, *__restrict qa = a.qa, *__restrict pb = a.pb, *__restrict qb = a.qb;
  const std::size_t next = a.next;
  const std::uint8_t *__restrict trust_bound = a.trust_bound, *__restrict bound_a = a.bound_a,
                     *__restrict bound_b = a.bound_b;
  std::uint8_t *__restrict code8 = a.code8, *__restrict trust8 = a.trust8, *__restrict full8 = a.full8,
               *__restrict change8 = a.change8, *__restrict cleared = a.cleared, *__restrict m0 = a.m0,
               *__restrict m1 = a.m1;
  const __m256i zero = _mm256_setzero_si256(), one_a = _mm256_set1_epi8(char(a.one_a)),
                one_b = _mm256_set1_epi8(char(a.one_b)), keep = _mm256_set1_epi8(char(a.keep)),
                keep_edge = _mm256_set1_epi8(char(a.keep_edge)), use_b = _mm256_set1_epi8(a.use_b ? -1 : 0);
  auto load = [](const std::uint8_t* p) { return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p)); };
  auto store = [](std::uint8_t* p, __m256i v) { _mm256_storeu_si256(reinterpret_cast<__m256i*>(p), v); };
  // m >= bound (unsigned): max(m, bound) == m.
  auto at_least = [](__m256i m, __m256i bound) { return _mm256_cmpeq_epi8(_mm256_max_epu8(m, bound), m); };
  for (int x0 = 0; x0 < tracked; x0 += 32) {
    const int x = x0 + 32 <= tracked ? x0 : tracked - 32;
    const __m256i va = load(pa + x), wa = load(qa + x), vb = load(pb + x), wb = load(qb + x);
    const __m256i vna = load(pa + x + next), wna = load(qa + x + next), vnb = load(pb + x + next),
                  wnb = load(qb + x + next);
    // s = p -| q (0 exactly where p <= q: the bit is clear), magnitude s | (q -| p).
    const __m256i sa = _mm256_subs_epu8(va, wa), sb = _mm256_subs_epu8(vb, wb);
    const __m256i sna = _mm256_subs_epu8(vna, wna), snb = _mm256_subs_epu8(vnb, wnb);
    const __m256i ma = _mm256_or_si256(sa, _mm256_subs_epu8(wa, va)), mb = _mm256_or_si256(sb, _mm256_subs_epu8(wb, vb));
    const __m256i mna = _mm256_or_si256(sna, _mm256_subs_epu8(wna, vna));
    const __m256i mnb = _mm256_or_si256(snb, _mm256_subs_epu8(wnb, vnb));
    const __m256i clear_a = _mm256_cmpeq_epi8(sa, zero), clear_b = _mm256_cmpeq_epi8(sb, zero);
    const __m256i clear_na = _mm256_cmpeq_epi8(sna, zero), clear_nb = _mm256_cmpeq_epi8(snb, zero);
    store(code8 + x, _mm256_or_si256(_mm256_and_si256(load(code8 + x), keep),
                                     _mm256_or_si256(_mm256_andnot_si256(clear_a, one_a),
                                                     _mm256_andnot_si256(clear_b, one_b))));
    const __m256i tb = load(trust_bound + x);
    store(trust8 + x, _mm256_or_si256(_mm256_and_si256(load(trust8 + x), keep),
                                      _mm256_or_si256(_mm256_and_si256(at_least(ma, tb), one_a),
                                                      _mm256_and_si256(at_least(mb, tb), one_b))));
    store(full8 + x, _mm256_or_si256(_mm256_and_si256(load(full8 + x), keep),
                                     _mm256_or_si256(_mm256_and_si256(at_least(ma, load(bound_a + x)), one_a),
                                                     _mm256_and_si256(at_least(mb, load(bound_b + x)), one_b))));
    const __m256i ca = _mm256_xor_si256(clear_a, clear_na);
    const __m256i cb = _mm256_and_si256(_mm256_xor_si256(clear_b, clear_nb), use_b);
    __m256i changed = _mm256_and_si256(load(change8 + x), keep);
    changed = _mm256_blendv_epi8(changed, one_a, ca);
    changed = _mm256_blendv_epi8(changed, one_b, cb);
    store(change8 + x, changed);
    if constexpr (kHigh) store(cleared + x, _mm256_andnot_si256(_mm256_or_si256(ca, cb), load(cleared + x)));
    __m256i v0 = _mm256_and_si256(load(m0 + x), keep_edge), v1 = _mm256_and_si256(load(m1 + x), keep_edge);
    v0 = _mm256_blendv_epi8(_mm256_blendv_epi8(v0, ma, ca), mb, cb);
    v1 = _mm256_blendv_epi8(_mm256_blendv_epi8(v1, mna, ca), mnb, cb);
    store(m0 + x, v0);
    store(m1 + x, v1);
  }
  return tracked;
}
#endif

#if defined(__AVX2__)
#pragma GCC diagnostic pop
#endif
