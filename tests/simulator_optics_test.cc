// The simulator's optics against real captures (kamino410/procam-calibration,
// outside the project; skipped when absent): the statistics that decide
// decoding, measured the same way (decode/optics.h) on the five real poses
// and on the simulator's rendering of a camera and projector like theirs
// (datasets/rigs/kamino410-like.json) looking at a matte board 3.4 m away,
// with the simulator's default optics. Each bit's median swing over white -
// black by its run length in camera pixels (the bright pixels'), the noise
// and the black level must agree within the tolerances below (the table
// printed is docs/simulator.md's).
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "polescan/bundle/capture_bundle.h"
#include "polescan/decode/optics.h"
#include "polescan/mesh/primitives.h"
#include "tests/kamino410.h"
#include "tests/support/solo_view.h"

namespace polescan {
namespace {

namespace fs = std::filesystem;

constexpr double kSwingTolerance = 0.06;  // absolute, per run-length bin of 2 .. 2048 camera pixels
constexpr double kNoiseTolerance = 0.15;  // relative, at 10% and 50% of full scale
constexpr double kBlackTolerance = 0.008;  // absolute, of full scale

TEST(SimulatorOptics, SwingsNoiseAndBlackMatchTheKamino410Captures) {
  const std::string data = kamino410::FindData();
  if (data.empty()) GTEST_SKIP() << "kamino410/procam-calibration data not found: the simulator's optics not compared";
  const fs::path work = fs::path(::testing::TempDir()) / "simulator_optics";
  fs::remove_all(work);
  fs::create_directories(work);
  // The real poses: their bins' medians averaged over the poses.
  std::vector<OpticsStatistics> real;
  for (int k = 0; k < 5; ++k) {
    const ImportOptions import = kamino410::ImportPose(data, work, k);
    RunImport(import);
    const CaptureReader reader(import.out_path);
    const RangefinderCapture& rf = reader.rangefinder(0);
    const std::vector<std::uint8_t> stack = reader.ReadStack<std::uint8_t>(0);
    const std::vector<ScanGeometry> scan = kamino410::ScanGeometries();
    const SpaceCodeResult decoded =
        DecodeSpaceCode(stack.data(), rf.camera.width, rf.camera.height, rf.sequence, 255.0, scan);
    real.push_back(MeasureOptics(stack.data(), rf.camera.width, rf.camera.height, rf.sequence, 255.0, scan, decoded));
  }
  // The simulator: the board 3.4 m away, turned 25 degrees, default optics.
  const Rig rig = LoadRig(std::string(POLESCAN_SOURCE_DIR) + "/datasets/rigs/kamino410-like.json");
  const Rangefinder& rf = rig.rangefinders[0];
  const Rigid3d board = rf.world_from_camera * Rigid3d(Eigen::AngleAxisd(25 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix(),
                                                      Eigen::Vector3d(0, 0, 3400));
  const std::unique_ptr<testing::SoloView> v =
      testing::RenderSoloView(rig, "P1-1", MakeSlab(board, 1200, 1000, 30), false, RenderOptions());
  const std::vector<std::uint16_t> wide = v->Stack();
  const std::vector<std::uint8_t> stack(wide.begin(), wide.end());
  std::vector<ScanGeometry> scan;
  for (const AxisCoding& a : rig.sequence.axes) {
    scan.push_back(ScanGeometryFor(rf.camera, rf.projector.lens, rf.camera_from_projector, a.axis));
  }
  const SpaceCodeResult decoded =
      DecodeSpaceCode(stack.data(), rf.camera.width, rf.camera.height, rig.sequence, 255.0, scan);
  const OpticsStatistics sim =
      MeasureOptics(stack.data(), rf.camera.width, rf.camera.height, rig.sequence, 255.0, scan, decoded);
  ASSERT_GT(sim.pixels, 100000);

  std::printf("| run length, camera px | kamino410 (5 poses: mean, range) | simulator | difference |\n|---|---|---|---|\n");
  for (int b = 1; b <= 10; ++b) {
    const double px = std::ldexp(1.0, b);
    double sum = 0, lo = 1e9, hi = -1e9;
    int n = 0;
    for (const OpticsStatistics& r : real) {
      if (const SwingBin* bin = FindBin(r.bright, px)) {
        sum += bin->median;
        lo = std::min(lo, bin->median);
        hi = std::max(hi, bin->median);
        ++n;
      }
    }
    ASSERT_EQ(n, 5) << "bin " << px;
    const SwingBin* s = FindBin(sim.bright, px);
    ASSERT_NE(s, nullptr) << "bin " << px;
    const double mean = sum / n;
    std::printf("%s\n", fmt::format("| {:g}-{:g} | {:.3f} ({:.3f}-{:.3f}) | {:.3f} | {:+.3f} |", px, 2 * px, mean, lo, hi,
                                    s->median, s->median - mean)
                            .c_str());
    EXPECT_NEAR(s->median, mean, kSwingTolerance) << "runs of " << px << " px";
  }
  double noise10 = 0, noise50 = 0, black = 0, contrast = 0;
  for (const OpticsStatistics& r : real) {
    noise10 += r.NoiseAt(0.1) / 5;
    noise50 += r.NoiseAt(0.5) / 5;
    black += r.black_p50 / 5;
    contrast += r.contrast_p95 / 5;
  }
  std::printf("%s\n", fmt::format("noise sigma at 10% / 50% of full scale: kamino410 {:.4f} / {:.4f}, simulator {:.4f} / "
                                  "{:.4f}; black {:.3f} / {:.3f}; white - black p95 {:.3f} / {:.3f}",
                                  noise10, noise50, sim.NoiseAt(0.1), sim.NoiseAt(0.5), black, sim.black_p50, contrast,
                                  sim.contrast_p95)
                          .c_str());
  EXPECT_NEAR(sim.NoiseAt(0.1), noise10, kNoiseTolerance * noise10);
  EXPECT_NEAR(sim.NoiseAt(0.5), noise50, kNoiseTolerance * noise50);
  EXPECT_NEAR(sim.black_p50, black, kBlackTolerance);
}

}  // namespace
}  // namespace polescan
