#include "polescan/fit/fit_measurements.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "polescan/mesh/primitives.h"

namespace polescan {
namespace {

// The fit: an ellipsoid whose section at z = 0 is a circle of radius 50 mm.
Girth FitGirth() {
  const TriangleMesh fit = MakeEllipsoid(50, 50, 400, Eigen::Vector3d::Zero());
  const Plane plane = Plane::Horizontal(0);
  return MeasureGirth(SliceMesh(fit, plane), plane, {Eigen::Vector3d::Zero()});
}

// A scanned ring of radius 52 mm (the scan a little larger than the fit),
// 0.3 mm noise, over the angles [0, covered * 2 pi), in a 2 mm band.
PointCloud Ring(double covered) {
  std::mt19937_64 random(7);
  std::normal_distribution<double> noise(0, 0.3);
  std::uniform_real_distribution<double> angle(0, covered * 2 * M_PI), z(-2, 2);
  PointCloud scan;
  for (int i = 0; i < 20000; ++i) {
    const double a = angle(random), r = 52 + noise(random);
    scan.Add(Eigen::Vector3f(float(r * std::cos(a)), float(r * std::sin(a)), float(z(random))),
             Eigen::Vector3f(float(std::cos(a)), float(std::sin(a)), 0), {0, 0, 0}, 0, 1);
  }
  return scan;
}

TEST(TapeOnScan, TakesTheScannedSurfaceWithItsNoiseAveraged) {
  const Girth on_fit = FitGirth();
  ASSERT_NEAR(on_fit.girth_mm, 2 * M_PI * 50, 1.0);
  const ScanMeasurement tape = TapeOnScan("test_girth", on_fit, Ring(1.0));
  EXPECT_EQ(tape.key, "test_girth");
  EXPECT_EQ(tape.source, "scan");
  EXPECT_NEAR(tape.value_mm, 2 * M_PI * 52, 1.0);  // the hull of raw points would read about 2 mm long
  EXPECT_NEAR(tape.scan_fraction, 1.0, 1e-9);
  EXPECT_EQ(tape.fit_mm, on_fit.girth_mm);
}

TEST(TapeOnScan, BridgesAHoleWithTheFit) {
  const Girth on_fit = FitGirth();
  const ScanMeasurement tape = TapeOnScan("test_girth", on_fit, Ring(0.75));
  EXPECT_EQ(tape.source, "scan+fit");
  EXPECT_GT(tape.value_mm, 2 * M_PI * 50);
  EXPECT_LT(tape.value_mm, 2 * M_PI * 52);
  EXPECT_NEAR(tape.scan_fraction, 0.75, 0.05);
}

TEST(TapeOnScan, WithoutScanPointsIsTheFitsGirth) {
  const Girth on_fit = FitGirth();
  const ScanMeasurement tape = TapeOnScan("test_girth", on_fit, PointCloud());
  EXPECT_EQ(tape.source, "fit");
  EXPECT_EQ(tape.value_mm, on_fit.girth_mm);
  EXPECT_EQ(tape.scan_fraction, 0);
}

}  // namespace
}  // namespace polescan
