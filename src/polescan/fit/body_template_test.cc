#include "polescan/fit/body_template.h"

#include <filesystem>
#include <fstream>
#include <set>

#include <gtest/gtest.h>

#include "polescan/measure/slice.h"
#include "polescan/util/error.h"
#include "tests/support/testing.h"

namespace polescan {
namespace {

const std::string kShipped = std::string(POLESCAN_SOURCE_DIR) + "/datasets/templates/body_template.ply";

const BodyTemplate& Shipped() {
  static const BodyTemplate t = ReadBodyTemplate(kShipped);
  return t;
}

TEST(BodyTemplate, ShippedTemplateIsWhatTheSpecPromises) {
  const BodyTemplate& t = Shipped();
  EXPECT_GE(t.mesh.num_vertices(), 8000);
  EXPECT_LE(t.mesh.num_vertices(), 20000);
  EXPECT_TRUE(AnalyzeTopology(t.mesh).IsClosedManifold());
  EXPECT_EQ(AnalyzeTopology(t.mesh).components, 1);
  // Standing on the floor, facing +X, about the median man's height.
  EXPECT_NEAR(t.mesh.Min().z(), 0.0, 1.0);
  EXPECT_GT(t.mesh.Max().z(), 1700.0);
  EXPECT_LT(t.mesh.Max().z(), 1800.0);
  for (const char* name : {"crotch", "acromion_left", "acromion_right", "vertex", "omphalion"}) {
    EXPECT_TRUE(t.landmark_vertices.count(name)) << name;
  }
}

TEST(BodyTemplate, LeftAndRightCurvesMirrorEachOther) {
  const BodyTemplate& t = Shipped();
  for (int c = kCurveArmscyeLeft; c <= kCurveAnkleRight; c += 2) {
    auto centroid = [&](int curve) {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (int v : t.curve_loops[std::size_t(curve)]) sum += t.mesh.vertices[std::size_t(v)];
      return Eigen::Vector3d(sum / double(t.curve_loops[std::size_t(curve)].size()));
    };
    const Eigen::Vector3d left = centroid(c), right = centroid(c + 1);
    EXPECT_GT(left.y(), 20.0) << FeatureCurveNames()[std::size_t(c)];
    EXPECT_NEAR(left.y(), -right.y(), 5.0) << FeatureCurveNames()[std::size_t(c)];
    EXPECT_NEAR(left.z(), right.z(), 5.0) << FeatureCurveNames()[std::size_t(c)];
  }
}

TEST(BodyTemplate, LevelCurvesAreHorizontalAndInOrder) {
  const BodyTemplate& t = Shipped();
  auto z_range = [&](int curve) {
    double lo = 1e9, hi = -1e9;
    for (int v : t.curve_loops[std::size_t(curve)]) {
      lo = std::min(lo, t.mesh.vertices[std::size_t(v)].z());
      hi = std::max(hi, t.mesh.vertices[std::size_t(v)].z());
    }
    return std::make_pair(lo, hi);
  };
  double above = 1e9;
  for (int c : {kCurveChest, kCurveUnderBust, kCurveWaist, kCurveHip, kCurveThighRight}) {
    const auto [lo, hi] = z_range(c);
    EXPECT_LT(hi - lo, 1e-6) << FeatureCurveNames()[std::size_t(c)];
    EXPECT_LT(hi, above) << FeatureCurveNames()[std::size_t(c)];
    above = lo;
  }
}

TEST(BodyTemplate, CheckNamesWhatIsWrong) {
  BodyTemplate t = Shipped();
  EXPECT_EQ(testing::ErrorOf<InputError>([&] { CheckBodyTemplate(t, "t.ply"); }), "(no error)");

  BodyTemplate bad_bits = t;
  bad_bits.mesh.vertex_curves[std::size_t(t.curve_loops[kCurveWaist][0])] = 0;
  EXPECT_EQ(testing::ErrorOf<InputError>([&] { CheckBodyTemplate(bad_bits, "t.ply"); }),
            "t.ply: curves: vertex " + std::to_string(t.curve_loops[kCurveWaist][0]) +
                " bits disagree with the curve loops");

  BodyTemplate open_loop = t;
  open_loop.curve_loops[kCurveKneeLeft].erase(open_loop.curve_loops[kCurveKneeLeft].begin() + 3);
  EXPECT_NE(testing::ErrorOf<InputError>([&] { CheckBodyTemplate(open_loop, "t.ply"); }).find("t.ply: curve knee_left: "), std::string::npos);

  BodyTemplate swapped = t;
  std::swap(swapped.curve_loops[kCurveElbowLeft], swapped.curve_loops[kCurveWristLeft]);
  const std::string swapped_error = testing::ErrorOf<InputError>([&] { CheckBodyTemplate(swapped, "t.ply"); });
  EXPECT_EQ(swapped_error.rfind("t.ply: curve elbow_left: lies between ", 0), 0u) << swapped_error;

  BodyTemplate relabelled = t;
  for (auto& label : relabelled.mesh.vertex_labels) {
    if (label == kPartHandLeft) label = kPartForearmLeft;
  }
  EXPECT_EQ(testing::ErrorOf<InputError>([&] { CheckBodyTemplate(relabelled, "t.ply"); }), "t.ply: label: 14 regions, expected 15");

  BodyTemplate no_curves = t;
  no_curves.mesh.vertex_curves.clear();
  EXPECT_EQ(testing::ErrorOf<InputError>([&] { CheckBodyTemplate(no_curves, "t.ply"); }), "t.ply: curves: missing (curve bits per vertex)");
}

TEST(BodyTemplate, WriteThenReadGivesTheSameTemplate) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "body_template_rw";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "t.ply").string();
  WriteBodyTemplate(path, Shipped(), "test");
  const BodyTemplate back = ReadBodyTemplate(path);
  EXPECT_EQ(back.mesh.vertices, Shipped().mesh.vertices);
  EXPECT_EQ(back.mesh.faces, Shipped().mesh.faces);
  EXPECT_EQ(back.mesh.vertex_labels, Shipped().mesh.vertex_labels);
  EXPECT_EQ(back.mesh.vertex_curves, Shipped().mesh.vertex_curves);
  EXPECT_EQ(back.curve_loops, Shipped().curve_loops);
  EXPECT_EQ(back.landmark_vertices, Shipped().landmark_vertices);
}

TEST(BodyTemplate, SidecarErrorsNameTheField) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "body_template_bad";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "t.ply").string();
  WriteBodyTemplate(path, Shipped(), "test");
  std::ifstream in(TemplateSidecarPath(path));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string version = "\"format_version\": \"1.0.0\"";
  const std::size_t at = text.find(version);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, version.size(), "\"format_version\": \"2.0.0\"");
  std::ofstream(TemplateSidecarPath(path)) << text;
  EXPECT_EQ(testing::ErrorOf<InputError>([&] { ReadBodyTemplate(path); }),
            (dir / "t.json").string() + ": format_version: unsupported major version 2.0.0");
}

}  // namespace
}  // namespace polescan
