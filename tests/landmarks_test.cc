// Landmarks found on any standing body mesh from slices alone
// (measure/landmarks.h) against the body generator's own: on generated men
// and women of the ANSUR II population, and on the MakeHuman bodies from
// outside polescan when present (../shared/data/makehuman).
#include <filesystem>

#include <gtest/gtest.h>

#include "polescan/body/body_generator.h"
#include "polescan/body/body_parameters.h"
#include "polescan/body/body_parts.h"
#include "polescan/measure/landmarks.h"
#include "polescan/mesh/mesh_io.h"
#include "polescan/simulate/placement.h"

namespace polescan {
namespace {

static_assert(kLandmarkZoneSubmental == kZoneSubmental && kLandmarkZoneAxillary == kZoneAxillary &&
                  kLandmarkZoneGroin == kZoneGroin,
              "the landmarks' zones are the generator's zone bits");

double Distance(const std::optional<Eigen::Vector3d>& found, const Eigen::Vector3d& truth) {
  return found ? (*found - truth).norm() : 1e9;
}

TEST(SurfaceLandmarks, GeneratedBodiesAgreeWithTheGenerator) {
  std::vector<BodyParameters> bodies = {MedianBody(Sex::kMale), MedianBody(Sex::kFemale)};
  for (int i = 0; i < 4; ++i) bodies.push_back(SampleBody(i % 2 ? Sex::kFemale : Sex::kMale, 3, i));
  for (const BodyParameters& p : bodies) {
    const GeneratedBody body = GenerateBody(p);
    const SurfaceLandmarks l = FindSurfaceLandmarks(body.mesh);
    const double crotch = Distance(l.crotch, body.landmarks.at(kLandmarkCrotch));
    const double submental = Distance(l.submental, body.landmarks.at("submental"));
    const double left = Distance(l.axilla_left, body.landmarks.at("axilla_left"));
    const double right = Distance(l.axilla_right, body.landmarks.at("axilla_right"));
    std::printf("%s: crotch %.1f mm, submental %.1f mm, axillae %.1f / %.1f mm off the generator's\n", p.id.c_str(),
                crotch, submental, left, right);
    for (const std::string& why : l.not_found) std::printf("  not found: %s\n", why.c_str());
    // Crotch within half its zone's radius of the generator's, the chin within 0.6
    // (measured: 20-37 and 4-27 mm; the generator puts its crotch point
    // anywhere from 3 to 65 mm behind the trunk's axis). The armpits within
    // the radius: on men 2-5 mm off, on women 29-54 mm, where the slices find
    // the arm joining the trunk 20-40 mm above the generator's point and
    // nearer the trunk (the zones still overlap).
    EXPECT_LT(crotch, kGroinRadiusMm / 2) << p.id;
    EXPECT_LT(submental, 0.6 * kSubmentalRadiusMm) << p.id;
    EXPECT_LT(left, kAxillaryRadiusMm) << p.id;
    EXPECT_LT(right, kAxillaryRadiusMm) << p.id;
  }
}

TEST(SurfaceLandmarks, MakeHumanBodiesHaveEveryLandmark) {
  std::string folder;
  for (const char* f : {POLESCAN_SOURCE_DIR "/../shared/data/makehuman", "/work/shared/data/makehuman"}) {
    if (std::filesystem::exists(std::string(f) + "/male-muscular.ply")) folder = f;
  }
  if (folder.empty()) GTEST_SKIP() << "MakeHuman bodies not found (../shared/data/makehuman)";
  for (const char* name : {"male-muscular", "male-slim-tall", "female-average", "female-heavy"}) {
    MeshPlacementOptions placement;
    placement.front = "-y";
    const TriangleMesh mesh = PlaceStanding(ReadMesh(folder + "/" + name + ".ply"), placement);
    const SurfaceLandmarks l = FindSurfaceLandmarks(mesh);
    auto height = [&](const std::optional<Eigen::Vector3d>& p) { return p ? p->z() / l.stature_mm : -1.0; };
    std::printf("%s: stature %.0f mm; crotch at %.3f, axillae at %.3f / %.3f, submental at %.3f of it\n", name,
                l.stature_mm, height(l.crotch), height(l.axilla_left), height(l.axilla_right), height(l.submental));
    for (const std::string& why : l.not_found) std::printf("  not found: %s\n", why.c_str());
    ASSERT_TRUE(l.crotch && l.axilla_left && l.axilla_right && l.submental) << name;
    // Where a body's proportions put them (ANSUR II: crotch height 0.44-0.49 of the stature, the armpit about
    // 0.72-0.78, the chin's underside about 0.84-0.88).
    EXPECT_GT(height(l.crotch), 0.40) << name;
    EXPECT_LT(height(l.crotch), 0.52) << name;
    for (double h : {height(l.axilla_left), height(l.axilla_right)}) {
      EXPECT_GT(h, 0.68) << name;
      EXPECT_LT(h, 0.82) << name;
    }
    EXPECT_GT(height(l.submental), 0.82) << name;
    EXPECT_LT(height(l.submental), 0.90) << name;
    EXPECT_EQ(ZonesAroundLandmarks(mesh, l).size(), mesh.vertices.size()) << name;
  }
}

}  // namespace
}  // namespace polescan
