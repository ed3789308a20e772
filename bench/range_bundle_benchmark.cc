// Range bundle I/O (format/range-bundle.md) at full size: the paper's 12 VGA
// rangefinders, written and read back, for a realistic scene (the synthetic
// sample: about 47k points per rangefinder) and for the worst case of
// compression (every pixel valid, noise in every mantissa bit).
#include <filesystem>

#include <benchmark/benchmark.h>

#include "polescan/bundle/range_bundle.h"
#include "polescan/bundle/range_sample.h"
#include "polescan/rig/rig.h"

namespace {

using namespace polescan;
namespace fs = std::filesystem;

CaptureMetadata PapersRigMetadata() {
  CaptureHeader header;
  header.created_utc = "2026-12-14T10:00:00Z";
  header.writer = "range_bundle_benchmark";
  header.subject_id = "S001";
  header.session_id = "session-1";
  const Rig rig = LoadRig(std::string(POLESCAN_SOURCE_DIR) + "/datasets/rigs/yamauchi2007.json");
  return MakeCaptureMetadata(rig, header, Provenance::ForTool("range_bundle_benchmark"));
}

const RangeBundle& Bundle(bool noisy) {
  static const RangeBundle sample = MakeSampleRangeBundle(PapersRigMetadata());
  static const RangeBundle worst = [] {
    RangeBundle bundle = MakeRangeBundleHeader(PapersRigMetadata(), "c.h5", std::string(64, '0'), "bench",
                                               Provenance::ForTool("range_bundle_benchmark"));
    std::uint64_t state = 12345;
    auto noise = [&] {
      state = state * 6364136223846793005ull + 1442695040888963407ull;
      return float((state >> 40) & 0xffff) / 65536.0f;
    };
    for (RangeImage& r : bundle.rangefinders) {
      for (std::size_t i = 0; i < r.num_pixels(); ++i) {
        r.mask[i] = kRangeValid;
        r.xyz_mm[3 * i] = 100 * noise() - 50;
        r.xyz_mm[3 * i + 1] = 100 * noise() - 50;
        r.xyz_mm[3 * i + 2] = 1000 + 100 * noise();
        r.projector_px[0][i] = 1000 * noise();
        r.contrast[i] = noise();
        r.residual_px[i] = noise();
        r.texture.data[3 * i] = std::uint16_t(255 * noise());
      }
      r.UpdateCounts();
    }
    return bundle;
  }();
  return noisy ? worst : sample;
}

std::string PathFor(bool noisy) {
  const fs::path dir = fs::temp_directory_path() / "polescan_range_bundle_benchmark";
  fs::create_directories(dir);
  return (dir / (noisy ? "noisy.h5" : "sample.h5")).string();
}

// Argument: 0 the sample scene, 1 the worst case.
void BM_WriteRangeBundle(benchmark::State& state) {
  const bool noisy = state.range(0) != 0;
  const RangeBundle& bundle = Bundle(noisy);
  const std::string path = PathFor(noisy);
  for (auto _ : state) WriteRangeBundle(path, bundle);
  state.counters["file_MB"] = double(fs::file_size(path)) / 1e6;
}
BENCHMARK(BM_WriteRangeBundle)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ReadRangeBundle(benchmark::State& state) {
  const bool noisy = state.range(0) != 0;
  const std::string path = PathFor(noisy);
  WriteRangeBundle(path, Bundle(noisy));
  for (auto _ : state) benchmark::DoNotOptimize(ReadRangeBundle(path).rangefinders.size());
}
BENCHMARK(BM_ReadRangeBundle)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ReadRangeBundleHeader(benchmark::State& state) {
  const std::string path = PathFor(false);
  WriteRangeBundle(path, Bundle(false));
  for (auto _ : state) benchmark::DoNotOptimize(ReadRangeBundle(path, RangeReadOptions{false}).rangefinders.size());
}
BENCHMARK(BM_ReadRangeBundleHeader)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
