// Decoding speed against OpenCV's GrayCodePattern on the same stack, and
// against the memory-bandwidth bound (the stack's bytes over memcpy's rate).
//
// The stack: a camera of 1280 x 1024 looking at a plane lit by a 1024 x 768
// projector with OpenCV's own Gray-code patterns (column bits then row bits,
// each with its inverse, then white and black: 42 frames of 8 bits), blurred
// and with noise. OpenCV decodes it pixel by pixel with getProjPixel (what
// its decode() does inside); polescan decodes the whole stack, plain
// (whole-stripe) and sub-stripe, and a crop of it small enough to stay in
// cache (what the decode costs when memory is no bound).
#include <algorithm>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/structured_light.hpp>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include "polescan/decode/space_code.h"
#include "polescan/rig/sequence.h"
#ifdef POLESCAN_BENCH_KERNEL_LOOPS
#include "decode_kernel_loops.h"
#endif

namespace {

constexpr int kCameraWidth = 1280, kCameraHeight = 1024;
constexpr int kProjectorWidth = 1024, kProjectorHeight = 768;

struct Stack {
  std::vector<cv::Mat> patterns;  // OpenCV's captured pattern images (no white/black)
  std::vector<std::uint8_t> frames;  // all 42 frames, frames x rows x columns
  polescan::PatternSequence sequence;
};

const Stack& TheStack() {
  static const Stack stack = [] {
    Stack s;
    cv::structured_light::GrayCodePattern::Params params;
    params.width = kProjectorWidth;
    params.height = kProjectorHeight;
    cv::Ptr<cv::structured_light::GrayCodePattern> gray = cv::structured_light::GrayCodePattern::create(params);
    std::vector<cv::Mat> projected;
    gray->generate(projected);
    cv::Mat white(kProjectorHeight, kProjectorWidth, CV_8U, cv::Scalar(255)), black(kProjectorHeight, kProjectorWidth, CV_8U, cv::Scalar(0));
    projected.push_back(white);
    projected.push_back(black);
    // Camera pixel -> projector pixel: a mildly tilted plane (affine).
    cv::Mat map_x(kCameraHeight, kCameraWidth, CV_32F), map_y(kCameraHeight, kCameraWidth, CV_32F);
    for (int y = 0; y < kCameraHeight; ++y) {
      for (int x = 0; x < kCameraWidth; ++x) {
        map_x.at<float>(y, x) = float(0.78 * x + 0.03 * y + 4);
        map_y.at<float>(y, x) = float(0.01 * x + 0.72 * y + 6);
      }
    }
    std::mt19937 random(7);
    std::normal_distribution<float> noise(0, 1.5f);
    for (const cv::Mat& p : projected) {
      cv::Mat warped, blurred;
      cv::remap(p, warped, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
      warped.convertTo(warped, CV_32F, 0.6, 12);
      cv::GaussianBlur(warped, blurred, cv::Size(0, 0), 0.9);
      cv::Mat image(kCameraHeight, kCameraWidth, CV_8U);
      for (int y = 0; y < kCameraHeight; ++y) {
        for (int x = 0; x < kCameraWidth; ++x) {
          image.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(blurred.at<float>(y, x) + noise(random));
        }
      }
      s.frames.insert(s.frames.end(), image.datastart, image.dataend);
      if (s.patterns.size() + 2 < projected.size()) s.patterns.push_back(image);
    }
    s.sequence = polescan::MakeOpenCvGrayCodeSequence(kProjectorWidth, kProjectorHeight);
    return s;
  }();
  return stack;
}

double Megapixels() { return double(kCameraWidth) * kCameraHeight / 1e6; }

// ms per megapixel of a decode of `megapixels` (the whole image by default).
void SetCounters(benchmark::State& state, double megapixels = Megapixels()) {
  state.counters["ms_per_MP"] = benchmark::Counter(1e3 / megapixels, benchmark::Counter::kIsIterationInvariantRate |
                                                                         benchmark::Counter::kInvert);
}

void BM_OpenCvGetProjPixel(benchmark::State& state) {
  const Stack& s = TheStack();
  cv::structured_light::GrayCodePattern::Params params;
  params.width = kProjectorWidth;
  params.height = kProjectorHeight;
  cv::Ptr<cv::structured_light::GrayCodePattern> gray = cv::structured_light::GrayCodePattern::create(params);
  // OpenCV's decode() calls it row after row on one thread; with more, the
  // rows are shared out (getProjPixel is const and keeps no state), so that
  // each of polescan's rows has an OpenCV row at the same thread count.
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, std::size_t(state.range(0)));
  for (auto _ : state) {
    std::vector<std::int64_t> decoded(kCameraHeight, 0);
    tbb::parallel_for(0, kCameraHeight, [&](int y) {
      cv::Point p;
      std::int64_t n = 0;
      for (int x = 0; x < kCameraWidth; ++x) n += !gray->getProjPixel(s.patterns, x, y, p);
      decoded[std::size_t(y)] = n;
    });
    benchmark::DoNotOptimize(decoded.data());
  }
  SetCounters(state);
}
// Argument: threads.
BENCHMARK(BM_OpenCvGetProjPixel)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(2)->UseRealTime();

void BM_PolescanDecode(benchmark::State& state) {
  const Stack& s = TheStack();
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, std::size_t(state.range(0)));
  polescan::SpaceCodeOptions options;
  options.sub_stripe = state.range(1) != 0;
  options.foreign_projectors = state.range(2) != 0;  // as for a view of a rig with slot-mates
  const std::vector<polescan::ScanGeometry> scan = {{true, 1, kProjectorWidth}, {false, 1, kProjectorHeight}};
  // Steady state, as when decoding view after view (and as memcpy below
  // reuses its destination): the result's arrays are reused.
  polescan::SpaceCodeResult r;
  for (auto _ : state) {
    polescan::DecodeSpaceCodeInto(s.frames.data(), kCameraWidth, kCameraHeight, s.sequence, 255.0, scan, options, &r);
    benchmark::DoNotOptimize(r.mask.data());
  }
  const std::int64_t valid = r.valid_pixels;
  state.counters["valid_fraction"] = double(valid) / (Megapixels() * 1e6);
  SetCounters(state);
}
// Arguments: threads, sub-stripe (0 whole-stripe, 1 sub-stripe), slot-mates
// (1: the foreign-light tests a view with slot-mates gets).
BENCHMARK(BM_PolescanDecode)
    ->Args({1, 0, 0})
    ->Args({2, 0, 0})
    ->Args({1, 1, 0})
    ->Args({2, 1, 0})
    ->Args({2, 1, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The same decoders on the stack's first 256 rows (42 frames of 1280 x 256,
// 13.8 MB, which stay in this machine's 32 MB L3 cache from run to run):
// what the decode costs when memory is no bound.
void BM_PolescanDecodeCached(benchmark::State& state) {
  constexpr int kRows = 256;
  static const std::vector<std::uint8_t> crop = [] {
    const Stack& s = TheStack();
    const std::size_t frame = std::size_t(kCameraWidth) * kCameraHeight, part = std::size_t(kCameraWidth) * kRows;
    std::vector<std::uint8_t> c;
    for (std::size_t f = 0; f * frame < s.frames.size(); ++f) {
      c.insert(c.end(), s.frames.begin() + std::ptrdiff_t(f * frame), s.frames.begin() + std::ptrdiff_t(f * frame + part));
    }
    return c;
  }();
  const Stack& s = TheStack();
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, std::size_t(state.range(0)));
  polescan::SpaceCodeOptions options;
  options.sub_stripe = state.range(1) != 0;
  const std::vector<polescan::ScanGeometry> scan = {{true, 1, kProjectorWidth}, {false, 1, kProjectorHeight}};
  polescan::SpaceCodeResult r;
  for (auto _ : state) {
    polescan::DecodeSpaceCodeInto(crop.data(), kCameraWidth, kRows, s.sequence, 255.0, scan, options, &r);
    benchmark::DoNotOptimize(r.mask.data());
  }
  SetCounters(state, double(kCameraWidth) * kRows / 1e6);
}
// Arguments: threads, sub-stripe (0 whole-stripe, 1 sub-stripe). One thread
// only: the crop makes two tiles, too few to share out evenly.
BENCHMARK(BM_PolescanDecodeCached)->Args({1, 0})->Args({1, 1})->Unit(benchmark::kMillisecond)->UseRealTime();

// Sub-stripe at 2 threads with each instruction-set kernel this CPU runs
// (the same bytes from each; DecodeSpaceCode picks the first).
void BM_PolescanDecodeInstructionSet(benchmark::State& state) {
  const Stack& s = TheStack();
  const std::vector<std::string> sets = polescan::DecodeInstructionSets();
  if (std::size_t(state.range(0)) >= sets.size()) {
    state.SkipWithError("instruction set not available here");
    return;
  }
  const std::string set = sets[std::size_t(state.range(0))];
  state.SetLabel(set);
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 2);
  const std::vector<polescan::ScanGeometry> scan = {{true, 1, kProjectorWidth}, {false, 1, kProjectorHeight}};
  polescan::SpaceCodeResult r;
  for (auto _ : state) {
    polescan::DecodeSpaceCodeInto(s.frames.data(), kCameraWidth, kCameraHeight, s.sequence, 255.0, scan, {}, &r, set);
    benchmark::DoNotOptimize(r.mask.data());
  }
  SetCounters(state);
}
// Argument: index into DecodeInstructionSets() (best first).
BENCHMARK(BM_PolescanDecodeInstructionSet)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// The bound: reading the stack's bytes at the rate memcpy moves memory, on
// one thread, and on two (each copying half; the decode's own 2 threads
// share the memory bus the same way).
void BM_MemcpyStack(benchmark::State& state) {
  const Stack& s = TheStack();
  std::vector<std::uint8_t> copy(s.frames.size());
  const int threads = int(state.range(0));
  for (auto _ : state) {
    if (threads == 1) {
      std::memcpy(copy.data(), s.frames.data(), s.frames.size());
    } else {
      tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
      const std::size_t part = (s.frames.size() + std::size_t(threads) - 1) / std::size_t(threads);
      tbb::parallel_for(0, threads, [&](int t) {
        const std::size_t begin = std::size_t(t) * part, end = std::min(s.frames.size(), begin + part);
        if (begin < end) std::memcpy(copy.data() + begin, s.frames.data() + begin, end - begin);
      });
    }
    benchmark::ClobberMemory();
  }
  state.counters["GB_per_s"] = benchmark::Counter(double(s.frames.size()) / 1e9, benchmark::Counter::kIsIterationInvariantRate);
  SetCounters(state);
}
BENCHMARK(BM_MemcpyStack)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

#ifdef POLESCAN_BENCH_KERNEL_LOOPS
// The AVX-512 kernel's two hottest loops on their own (decode_kernel_loops.h),
// on synthetic data of the stack's width: the fit's moments (an axis scanned
// along columns, window 3; ns per 16 pixels) and pass 1's sweep of a pair of
// bits (five pairs per row, the next pixel along the row; ns per 64 pixels).
// Argument: rows, so where the data lives: 1 row (L1), a tile's 72 rows or a
// 64-row stack (L2 / L3), 1024 rows (memory).
bool KernelLoopsRunHere(benchmark::State& state) {
  if (__builtin_cpu_supports("x86-64-v4")) return true;
  state.SkipWithError("no AVX-512 here");
  return false;
}

// Runs `pass` (which returns the blocks it did) per iteration; the counter
// ns_per_block is the time per block.
template <typename Pass>
void RunLoop(benchmark::State& state, Pass pass, void* output) {
  long blocks = 0;
  for (auto _ : state) {
    blocks += pass();
    benchmark::DoNotOptimize(output);
    benchmark::ClobberMemory();
  }
  state.counters["ns_per_block"] =
      benchmark::Counter(double(blocks) / 1e9, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_FitMomentsLoop(benchmark::State& state) {
  if (!KernelLoopsRunHere(state)) return;
  const int rows = int(state.range(0)), cols = kCameraWidth, pad = 4, pitch = cols + 2 * pad;
  const std::size_t size = std::size_t(rows + 2 * pad) * std::size_t(pitch);
  std::vector<float> edge_t(size), edge_c(size);
  std::vector<std::uint16_t> words(size);
  std::mt19937 random(5);
  std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
  for (std::size_t i = 0; i < size; ++i) {
    edge_t[i] = uniform(random) < 0.78f ? uniform(random) : -1.0f;  // an edge in 78% of the intervals
    edge_c[i] = float(i % 1024);
    words[i] = std::uint16_t(i % 1024);
  }
  const std::size_t row = static_cast<std::size_t>(cols);
  std::vector<float> reference(row), mean_square(row), alpha(row);
  std::vector<std::int32_t> flags(row);
  const polescan::decode_bench::FitLoopData data{edge_t.data(), edge_c.data(),      words.data(), rows,
                                                 cols,          pitch,              pad,          reference.data(),
                                                 mean_square.data(), alpha.data(), flags.data()};
  RunLoop(state, [&] { return polescan::decode_bench::FitMomentsRows(data); }, alpha.data());
}
BENCHMARK(BM_FitMomentsLoop)->Arg(1)->Arg(72)->Arg(1024)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SweepPairLoop(benchmark::State& state) {
  if (!KernelLoopsRunHere(state)) return;
  const int rows = int(state.range(0)) + 1, cols = kCameraWidth, frames = 42;
  std::vector<std::uint8_t> stack(std::size_t(frames) * std::size_t(rows) * std::size_t(cols));
  std::mt19937 random(6);
  for (std::uint8_t& v : stack) v = std::uint8_t(random());
  std::vector<std::uint8_t> planes(13 * static_cast<std::size_t>(cols));
  const polescan::decode_bench::SweepLoopData data{stack.data(), frames, rows, cols, planes.data()};
  RunLoop(state, [&] { return polescan::decode_bench::SweepPairRows(data); }, planes.data());
}
BENCHMARK(BM_SweepPairLoop)->Arg(1)->Arg(64)->Arg(1024)->Unit(benchmark::kMillisecond)->UseRealTime();
#endif

}  // namespace

BENCHMARK_MAIN();
