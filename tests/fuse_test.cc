// polescan-fuse's core on a simulated capture of the median man through the
// paper's rig (default noise and sway), calibrated from a cylinder capture of
// the same session: distance to the true surface, seams, what sway correction
// and the outlier tests buy, and bad input.
#include <filesystem>
#include <memory>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "polescan/body/body_generator.h"
#include "polescan/body/body_parameters.h"
#include "polescan/body/body_parts.h"
#include "polescan/bundle/truth_bundle.h"
#include "polescan/calib/calibration_file.h"
#include "polescan/calib/rig_calibration.h"
#include "polescan/decode/decode_capture.h"
#include "polescan/fuse/cloud_truth.h"
#include "polescan/fuse/fuse.h"
#include "polescan/mesh/mesh_io.h"
#include "polescan/rig/rig.h"
#include "polescan/simulate/acquire.h"
#include "polescan/simulate/subject.h"
#include "polescan/util/atomic_file.h"
#include "polescan/util/json.h"
#include "tests/support/testing.h"

namespace polescan {
namespace {

const std::string kRig = std::string(POLESCAN_SOURCE_DIR) + "/datasets/rigs/yamauchi2007.json";
const std::string kTarget = std::string(POLESCAN_SOURCE_DIR) + "/datasets/targets/yamauchi2007-cylinder.json";

struct Study {
  std::filesystem::path dir;
  RangeBundle body;
  RangeBundle body_unmasked;  // decoded without the floating-fragment mask: fusion's own outlier tests must do it
  CalibrationFile calibration;
};

const Study& TheStudy() {
  static const Study study = [] {
    Study s;
    s.dir = testing::FreshDir("fuse", "study");
    const Rig rig = LoadRig(kRig);
    AcquireOptions options;
    options.seed = 1;
    // The cylinder, decoded and calibrated.
    options.subject_id = "cylinder";
    std::filesystem::create_directories(s.dir / "cylinder-truth");
    RunAcquire(rig, rig, *MakeCylinderTarget({}), options, Provenance::ForTool("test"), (s.dir / "cylinder.h5").string(),
               (s.dir / "cylinder-truth").string());
    DecodeSummary summary;
    const RangeBundle cylinder = DecodeCapture((s.dir / "cylinder.h5").string(), DecodeOptions{}, &summary);
    const RigCalibration c = CalibrateRig(cylinder, "cylinder", LoadCylinderTarget(kTarget), {});
    const std::string calibration = (s.dir / "calibration.json").string();
    WriteFileAtomically(calibration, CalibrationJson(c, cylinder, Provenance::ForTool("test"), nullptr).dump());
    s.calibration = ReadCalibration(calibration);
    // The ANSUR II median man with his hair, the same session (the same true rig).
    const GeneratedBody body = GenerateBody(MedianBody(Sex::kMale));
    const double hair_above = body.landmarks.count("vertex") ? body.landmarks.at("vertex").z() - 90.0 : 1e9;
    TriangleMesh mesh = body.mesh;
    mesh.vertex_zones = body.zones;
    const std::unique_ptr<Subject> subject =
        MakeSkinSubject(mesh, SkinOptions{}, "median man", body.ToTruthJson(), kPartHead, hair_above);
    options.subject_id = "S0";
    std::filesystem::create_directories(s.dir / "truth");
    RunAcquire(rig, rig, *subject, options, Provenance::ForTool("test"), (s.dir / "body.h5").string(),
               (s.dir / "truth").string());
    s.body = DecodeCapture((s.dir / "body.h5").string(), DecodeOptions{}, &summary);
    DecodeOptions unmasked;
    unmasked.floating_fragment_max_px = 0;
    s.body_unmasked = DecodeCapture((s.dir / "body.h5").string(), unmasked, &summary);
    return s;
  }();
  return study;
}

CloudTruthReport Fuse(const FuseOptions& options, FuseReport* report, PointCloud* cloud = nullptr,
                      const RangeBundle* range = nullptr) {
  const PointCloud c = FuseRangeImages(range ? *range : TheStudy().body, "body.h5", TheStudy().calibration,
                                       "calibration.json", options, report);
  const CloudTruthReport t =
      CompareCloudWithTruth(c, TrueSurfaceAtSlot((TheStudy().dir / "truth").string(), report->reference_slot), {});
  std::cout << fmt::format("{} points, mean {:.3f} mm, RMS {:.3f}, p99 {:.3f}, max {:.2f}, {} beyond 5 mm; coverage {:.2f}%; "
                           "seams median {:.3f} mm, p95 {:.3f} mm\n",
                           t.points, t.mean_mm, t.rms_mm, t.p99_mm, t.max_mm, t.over_5mm, 100 * t.coverage,
                           t.seam_median_mm, t.seam_p95_mm);
  if (cloud) *cloud = c;
  return t;
}

// The default fusion, computed once for the tests below.
struct Default {
  FuseReport report;
  PointCloud cloud;
  CloudTruthReport truth;
};
const Default& TheDefault() {
  static const Default d = [] {
    Default x;
    x.truth = Fuse({}, &x.report, &x.cloud);
    return x;
  }();
  return d;
}

TEST(Fuse, ThePapersRigMeetsTheAccuracyTargets) {
  const CloudTruthReport& t = TheDefault().truth;
  const PointCloud& cloud = TheDefault().cloud;
  EXPECT_LE(t.mean_mm, 0.5);
  EXPECT_LE(t.p99_mm, 2.0);
  EXPECT_EQ(t.over_5mm, 0);  // the slot-mates' light decoded in shadows is gone
  // Single layer where views meet. (With the simulator's optics matched to
  // a real camera, docs/simulator.md, each view's own noise is 1.4x what it
  // was before, and so are the seams: 0.34 / 1.47 mm where they were
  // 0.20 / 0.80.)
  EXPECT_LE(t.seam_median_mm, 0.4);
  EXPECT_LE(t.seam_p95_mm, 1.6);
  EXPECT_GE(t.coverage, 0.80);
  EXPECT_GT(t.points, 500000);
  // Chin, armpits and groin reported apart (the truth's subject.ply carries the zones).
  ASSERT_EQ(t.zones.size(), 3u);
  for (const CloudTruthReport::Part& z : t.zones) {
    EXPECT_GT(z.samples, 100) << z.name;
    std::cout << fmt::format("  {}: {:.1f}% of {}\n", z.name, 100 * z.coverage, z.samples);
  }
  // Every point oriented and coloured, and views recorded.
  EXPECT_TRUE(cloud.Validate().empty());
  EXPECT_EQ(cloud.normals.size(), cloud.size());
  for (std::size_t i = 0; i < cloud.size(); i += 997) EXPECT_NEAR(cloud.normals[i].norm(), 1.0f, 1e-4f);
  // Deterministic.
  FuseReport again;
  const PointCloud second = FuseRangeImages(TheStudy().body, "body.h5", TheStudy().calibration, "calibration.json", {}, &again);
  EXPECT_EQ(second.positions, cloud.positions);
  EXPECT_EQ(second.quality, cloud.quality);
}

TEST(Fuse, SwayCorrectionAndOutlierTestsEachMatter) {
  FuseReport report;
  FuseOptions no_sway;
  no_sway.align_slots = false;
  const CloudTruthReport swayed = Fuse(no_sway, &report);
  const CloudTruthReport& full = TheDefault().truth;
  EXPECT_GT(swayed.mean_mm, 3 * full.mean_mm);  // 4 mm of sway between slots doubles the surface
  EXPECT_GT(swayed.seam_median_mm, 2.5 * full.seam_median_mm);
  // Decoded without its floating-fragment mask, the slot-mates' light in the shadows is there; fusion's
  // own outlier tests (a second line of defence) remove it.
  FuseOptions no_outliers;
  no_outliers.fragment_max_px = 0;
  no_outliers.free_space_margin_mm = 0;
  const CloudTruthReport raw = Fuse(no_outliers, &report, nullptr, &TheStudy().body_unmasked);
  const CloudTruthReport cleaned = Fuse({}, &report, nullptr, &TheStudy().body_unmasked);
  EXPECT_GT(raw.over_5mm, 100);
  EXPECT_EQ(cleaned.over_5mm, 0);
  EXPECT_EQ(full.over_5mm, 0);
}

TEST(Fuse, BadInputIsRefused) {
  CalibrationFile other = TheStudy().calibration;
  other.rig_id = "quad1280";
  FuseReport report;
  std::string error = testing::ErrorOf([&] { FuseRangeImages(TheStudy().body, "body.h5", other, "q.json", {}, &report); });
  EXPECT_NE(error.find("body.h5: rig_id \"yamauchi2007\", but q.json: rig_id \"quad1280\""), std::string::npos) << error;
  CalibrationFile missing = TheStudy().calibration;
  missing.rangefinders.pop_back();
  error = testing::ErrorOf([&] { FuseRangeImages(TheStudy().body, "body.h5", missing, "m.json", {}, &report); });
  EXPECT_NE(error.find("m.json: rangefinders: no rangefinder P3-4"), std::string::npos) << error;
  RangeBundle empty = TheStudy().body;
  for (RangeImage& image : empty.rangefinders) {
    std::fill(image.mask.begin(), image.mask.end(), std::uint8_t(kRangeLowContrast));
  }
  error = testing::ErrorOf([&] { FuseRangeImages(empty, "dark.h5", TheStudy().calibration, "c.json", {}, &report); });
  EXPECT_NE(error.find("dark.h5: no range point survives"), std::string::npos) << error;
}

}  // namespace
}  // namespace polescan
