// Internal to the decoder: the scalar per-pixel fallbacks (SpaceCodeOptions::
// fallback), included inside an internal namespace by the tile kernel
// (space_code_tile.inl, once per instruction set) and by space_code.cc (the
// fallbacks after the tiles), so that every copy has internal linkage and
// none compiled for a wider instruction set can stand in for another. Plain
// operators and builtins only. Needs space_code_kernel.h.

inline std::uint32_t PixelGrayToBinary(std::uint32_t gray) {
  gray ^= gray >> 1;
  gray ^= gray >> 2;
  gray ^= gray >> 4;
  gray ^= gray >> 8;
  return gray;
}

// What the fallbacks of one coded axis need (SpaceCodeOptions::fallback).
struct FallbackAxis {
  const KernelAxis* axis = nullptr;
  float w = 1, offset_px = 0, sign = 1;
  std::int32_t gray_mask = 0;   // all ones for Gray code
  double noise_a = 0, noise_g = 0;  // the stack's NoiseModel
  float certain_k2 = 0;
  double systematic_fraction = 0;
  int max_block_bits = 0;
  int window = 0;               // fallback_window_px
  double floor_var = 0, max_chi2 = 0, max_sigma_px = 0;
};

// The fallbacks' constants of one axis of the plan.
inline FallbackAxis FallbackAxisOf(const KernelPlan& plan, const KernelAxis& axis) {
  FallbackAxis fallback;
  fallback.axis = &axis;
  fallback.w = float(axis.coding.stripe_width_px);
  fallback.offset_px = float(axis.coding.offset_px);
  fallback.sign = float(axis.scan.sign);
  fallback.gray_mask = axis.gray ? -1 : 0;
  fallback.noise_a = plan.noise_a;
  fallback.noise_g = plan.noise_g;
  fallback.certain_k2 = plan.certain_k2;
  fallback.systematic_fraction = plan.systematic_fraction;
  fallback.max_block_bits = plan.max_block_bits;
  fallback.window = plan.fallback_window;
  fallback.floor_var = double(plan.noise_fit_floor_var);
  fallback.max_chi2 = double(plan.noise_fit_max_chi2);
  fallback.max_sigma_px = double(plan.noise_fit_max_sigma) * double(fallback.w);
  return fallback;
}

// The code fallback's reading of a pixel's bits (SpaceCodeOptions::fallback,
// step 2): each bit's d summed over the pixel and its neighbours within
// `radius` along the stripes (across the axis's scan direction, where the
// code changes least), those with white - black of at least `min_contrast`
// and an unsaturated white; the sum's sign is the bit, and a bit is
// uncertain when the sum is below certain_bit_sigmas of its error (its
// noise, and a systematic part that does not average down). Returns
// the code word and how many of the finest bits are uncertain, counted
// from bit 0 (the first certain bit ends the count). The caller checks it
// against the pixel's own confident bits (AgreesAboveBlock): neighbours
// across an occluding edge, on other surface, must not outvote them.
struct AveragedCode {
  std::uint32_t word = 0;
  int uncertain = 0;
};
template <typename T>
AveragedCode ReadAveragedCode(const FallbackAxis& fallback, const T* stack, int width, int height, int x, int y, int radius,
                              int white, int black, int min_contrast, int full_scale, bool reject_saturated) {
  const KernelAxis& axis = *fallback.axis;
  const std::size_t plane = std::size_t(width) * std::size_t(height);
  const bool has_white_black = white >= 0 && black >= 0;
  // The pixels summed: along columns for an axis scanned along rows, else along rows.
  std::size_t pixels[17] = {};
  int count = 0;
  for (int k = -radius; k <= radius; ++k) {
    const int nx = axis.scan.along_rows ? x : x + k, ny = axis.scan.along_rows ? y + k : y;
    if (nx < 0 || ny < 0 || nx >= width || ny >= height) continue;
    const std::size_t i = std::size_t(ny) * std::size_t(width) + std::size_t(nx);
    if (k != 0 && has_white_black) {
      const int w = int(stack[std::size_t(white) * plane + i]), b = int(stack[std::size_t(black) * plane + i]);
      if (w - b < min_contrast || (reject_saturated && w >= full_scale)) continue;
    }
    pixels[count++] = i;
  }
  AveragedCode code;
  bool counting = true;
  for (int bit = 0; bit < axis.coding.code_bits; ++bit) {
    // The sum, its noise variance, and its systematic error (which does not
    // average down: systematic_fraction of the contrast per pixel, and half
    // a sample for a threshold halfway between white and black).
    double sum = 0, variance = 0, systematic = 0;
    for (int m = 0; m < count; ++m) {
      const std::size_t i = pixels[m];
      const double p = double(stack[std::size_t(axis.plain[bit]) * plane + i]);
      const double w = has_white_black ? double(stack[std::size_t(white) * plane + i]) : 0.0;
      const double b = has_white_black ? double(stack[std::size_t(black) * plane + i]) : 0.0;
      if (axis.inverse[bit] >= 0) {
        const double q = double(stack[std::size_t(axis.inverse[bit]) * plane + i]);
        sum += p - q;
        variance += 2 * fallback.noise_a + fallback.noise_g * (has_white_black ? w + b : p + q);
        systematic += fallback.systematic_fraction * (has_white_black ? w - b : p + q);
      } else {
        sum += p - 0.5 * (w + b);
        variance += 1.5 * fallback.noise_a + 0.75 * fallback.noise_g * (w + b);
        systematic += fallback.systematic_fraction * (w - b) + 0.5;
      }
    }
    if (sum > 0) code.word |= 1u << bit;
    if (counting && sum * sum < double(fallback.certain_k2) * (variance + systematic * systematic)) {
      ++code.uncertain;
    } else {
      counting = false;
    }
  }
  return code;
}

// The code fallback's reading (SpaceCodeOptions::fallback, step 2): the
// pixel's own bits, or their sums along the stripes where those leave fewer
// of the finest bits uncertain (on curved surfaces the stripes bend away
// from the image axis and the sums mix codes; where the own bits are weak,
// as in dark patches on real captures, the sums are far better).
template <typename T>
AveragedCode ReadPixelCode(const FallbackAxis& fallback, const T* stack, int width, int height, int x, int y, int radius,
                           int white, int black, int min_contrast, int full_scale, bool reject_saturated) {
  const AveragedCode own =
      ReadAveragedCode(fallback, stack, width, height, x, y, 0, white, black, min_contrast, full_scale, reject_saturated);
  if (radius == 0 || own.uncertain == 0) return own;
  const AveragedCode summed =
      ReadAveragedCode(fallback, stack, width, height, x, y, radius, white, black, min_contrast, full_scale, reject_saturated);
  return summed.uncertain < own.uncertain ? summed : own;
}

// Whether the code word's bits from `bits` up (those its block of 2^bits
// stripes fixes) agree with every one of the pixel's own confident bits
// among them (`word`, `trusted`: the pixel's code word and confident bits).
inline bool AgreesAboveBlock(std::uint32_t block_word, int bits, std::uint32_t word, std::uint32_t trusted) {
  const std::uint32_t fixed = ~((1u << bits) - 1u);
  return (trusted & fixed & (block_word ^ word)) == 0;
}

// Whether a pixel lies inside the lit surface rather than on its edge: none
// of its 8 neighbours is masked for its contrast or saturation (`mask` at the
// pixel, rows `pitch` apart; the tile's padding, beyond the image, counts
// as low contrast), or the pixel's own white - black is at least half its
// brightest neighbour's (`contrast`, the same layout): a footprint cut by
// the edge of the surface loses contrast, a dark patch beside darker ones
// does not.
inline bool InsideLitSurface(const std::uint8_t* mask, const std::int32_t* contrast, std::ptrdiff_t pitch) {
  std::uint8_t any = 0;
  std::int32_t brightest = 0;
  for (std::ptrdiff_t dy = -1; dy <= 1; ++dy) {
    for (std::ptrdiff_t dx = -1; dx <= 1; ++dx) {
      any |= mask[dy * pitch + dx];
      brightest = contrast[dy * pitch + dx] > brightest ? contrast[dy * pitch + dx] : brightest;
    }
  }
  return (any & (kRangeLowContrast | kRangeSaturated)) == 0 || 2 * contrast[0] >= brightest;
}

// The centre of the block of 2^bits stripes that the code word gives once
// its `bits` finest bits are dropped (bits = 0: the stripe's centre).
inline double BlockCentre(const FallbackAxis& fallback, std::uint32_t word, int bits) {
  const std::uint32_t stripe = word ^ (std::uint32_t(fallback.gray_mask) & (PixelGrayToBinary(word) ^ word));
  const std::uint32_t block = stripe >> bits;
  const double first = double(block << bits);
  const double centre = bits == 0 ? first + 0.5 : first + double(1u << (bits - 1));
  return double(fallback.offset_px) + centre * double(fallback.w) - 0.5;
}

// The noise fit of one pixel (SpaceCodeOptions::fallback, step 1): the
// edges of intervals -window .. window - 1 along its scan line, strong and
// weak, position u against coordinate c by weighted least squares (the
// positions are what the noise moves; the coordinates are exact), with up
// to 3 worst edges dropped while the fit is poor. `et`, `ec`, `ev` point at
// the pixel's own interval; `reference` is its plain decode. Returns
// whether the fit passes its own tests (the bits' are the caller's), with
// its coordinate, its RMS residual (projector px) and the predicted sigma
// of the coordinate (projector px).
struct NoiseFitResult {
  bool ok = false;
  double coordinate = 0, rms_px = 0, sigma_px = 0;
};
inline NoiseFitResult NoiseFitPixel(const FallbackAxis& fallback, const float* et, const float* ec, const float* ev,
                                    std::ptrdiff_t line_step, double reference, bool line_end) {
  NoiseFitResult result;
  double u[16], dc[16], weight[16];
  int n = 0;
  for (int j = -fallback.window; j < fallback.window; ++j) {
    const float t_raw = et[std::ptrdiff_t(j) * line_step];
    if (!(t_raw >= 0.0f || t_raw <= -2.0f)) continue;
    const double t = t_raw >= 0.0f ? double(t_raw) : -2.0 - double(t_raw);
    const double variance = double(ev[std::ptrdiff_t(j) * line_step]) + fallback.floor_var;
    if (!(variance > 0)) continue;
    u[n] = double(j) + t;
    dc[n] = double(ec[std::ptrdiff_t(j) * line_step]) - reference;
    weight[n] = 1.0 / variance;
    ++n;
  }
  double a = 0, b = 0, chi2 = 0, s = 0, sc = 0, scc = 0;
  for (int attempt = 0; attempt < 4; ++attempt) {
    if (n < 2) return result;
    double su = 0, scu = 0;
    s = sc = scc = 0;
    for (int e = 0; e < n; ++e) {
      s += weight[e];
      sc += weight[e] * dc[e];
      su += weight[e] * u[e];
      scc += weight[e] * dc[e] * dc[e];
      scu += weight[e] * dc[e] * u[e];
    }
    const double det = s * scc - sc * sc;
    if (!(det > 1e-12 * s * s)) return result;
    b = (s * scu - sc * su) / det;
    a = (su - b * sc) / s;
    chi2 = 0;
    int worst = 0;
    double worst_term = -1;
    for (int e = 0; e < n; ++e) {
      const double r = u[e] - a - b * dc[e];
      const double term = weight[e] * r * r;
      chi2 += term;
      if (term > worst_term) {
        worst_term = term;
        worst = e;
      }
    }
    if (n <= 3 || !(chi2 > fallback.max_chi2 * double(n - 2))) break;
    for (int e = worst; e + 1 < n; ++e) {
      u[e] = u[e + 1];
      dc[e] = dc[e + 1];
      weight[e] = weight[e + 1];
    }
    --n;
  }
  const int dof = n - 2;
  if (dof > 0 && chi2 > fallback.max_chi2 * double(dof)) return result;
  if (!(b * double(fallback.sign) > 0)) return result;
  bool before = false, after = false;
  double nearest = 1e30;
  for (int e = 0; e < n; ++e) {
    before |= u[e] <= 0;
    after |= u[e] >= 0;
    nearest = (__builtin_fabs(u[e]) < nearest ? __builtin_fabs(u[e]) : nearest);
  }
  if (!((before && after) || (line_end && nearest <= 1.0))) return result;
  // The coordinate where the line crosses the pixel (u = 0), and its
  // predicted variance (the line's at that coordinate, in u, over b^2),
  // scaled up by a chi^2 above one per degree of freedom.
  const double at = -a / b;
  const double spread = scc - sc * sc / s;
  double variance_u = 1.0 / s + (at - sc / s) * (at - sc / s) / spread;
  if (dof > 0 && chi2 > double(dof)) variance_u *= chi2 / double(dof);
  result.sigma_px = __builtin_sqrt(variance_u) / __builtin_fabs(b);
  if (!(result.sigma_px <= fallback.max_sigma_px)) return result;
  double sum2 = 0;
  for (int e = 0; e < n; ++e) {
    const double r = (u[e] - a - b * dc[e]) / b;
    sum2 += r * r;
  }
  result.coordinate = reference + at;
  result.rms_px = __builtin_sqrt(sum2 / double(n));
  result.ok = true;
  return result;
}

// Whether `coordinate` agrees with every bit the pixel decodes with
// confidence, up to half a stripe either side (the fine fit's test).
inline bool AgreesWithTrusted(const FallbackAxis& fallback, double coordinate, std::int32_t word, std::int32_t trusted) {
  const double shifted = (coordinate + 0.5 - double(fallback.offset_px)) / double(fallback.w) + 65536.0;
  const std::int32_t s_lo = std::int32_t(shifted - 0.5) - 65536, s_hi = std::int32_t(shifted + 0.5) - 65536;
  const std::int32_t word_lo = s_lo ^ (fallback.gray_mask & (s_lo >> 1));
  const std::int32_t word_hi = s_hi ^ (fallback.gray_mask & (s_hi >> 1));
  return (trusted & (word_lo ^ word) & (word_hi ^ word)) == 0;
}

