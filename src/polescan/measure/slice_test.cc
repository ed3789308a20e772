#include "polescan/measure/slice.h"

#include <cmath>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "polescan/measure/internal/test_shapes.h"
#include "polescan/util/error.h"

namespace polescan {
namespace {

using testing::Append;
using testing::Ellipse;
using testing::EllipsePerimeter;
using testing::Prism;
using testing::Rectangle;

// The perimeter of an n-gon inscribed in the ellipse differs from the ellipse
// by about P (2 pi / n)^2 / 24: 0.0025 mm for 2000 vertices and P = 800 mm.
constexpr int kFine = 2000;

TEST(Slice, EllipticCylinderGirthIsTheEllipsePerimeter) {
  const TriangleMesh cylinder = Prism(Ellipse(150, 100, kFine), 0, 1000, 3);
  EXPECT_TRUE(AnalyzeTopology(cylinder).IsClosedManifold());
  const Plane plane = Plane::Horizontal(321.5);
  const std::vector<Contour> contours = SliceMesh(cylinder, plane);
  ASSERT_EQ(contours.size(), 1u);
  // A point on every vertical edge and on every diagonal of the side quads.
  EXPECT_EQ(contours[0].points.size(), std::size_t(2 * kFine));
  EXPECT_GT(contours[0].SignedArea(), 0) << "outer contours run counter-clockwise";
  EXPECT_NEAR(contours[0].SignedArea(), M_PI * 150 * 100, 0.01 * M_PI * 150 * 100);
  const double exact = EllipsePerimeter(150, 100);
  EXPECT_NEAR(contours[0].Perimeter(), exact, 0.01);
  const Girth girth = MeasureGirth(contours, plane, {Eigen::Vector3d(0, 0, 321.5)});
  EXPECT_NEAR(girth.girth_mm, exact, 0.01);
  EXPECT_NEAR(girth.perimeter_mm, exact, 0.01);
}

TEST(Slice, BoxGirthIsTwiceWidthPlusDepth) {
  const TriangleMesh box = Prism(Rectangle(-150, -100, 150, 100), 0, 500, 3);
  for (double z : {1.0, 249.0, 250.0 /* through a ring of vertices */, 500.0 /* through the top cap */}) {
    const Plane plane = Plane::Horizontal(z);
    const std::vector<Contour> contours = SliceMesh(box, plane);
    ASSERT_EQ(contours.size(), 1u) << "z = " << z;
    EXPECT_NEAR(contours[0].Perimeter(), 1000.0, 1e-9) << "z = " << z;
    EXPECT_NEAR(MeasureGirth(contours, plane, {Eigen::Vector3d(0, 0, z)}).girth_mm, 1000.0, 1e-9);
    for (const auto& p : contours[0].points) EXPECT_DOUBLE_EQ(p.z(), z);
  }
  // A plane in the bottom face cuts nothing (vertices on the plane count as above it).
  EXPECT_TRUE(SliceMesh(box, Plane::Horizontal(0.0)).empty());
  EXPECT_TRUE(SliceMesh(box, Plane::Horizontal(600.0)).empty());
}

TEST(Slice, ConcaveSliceGirthIsItsConvexHull) {
  // An L: perimeter 800 mm; the tape bridges the notch with a 100 sqrt(2) diagonal.
  const std::vector<Eigen::Vector2d> l_shape = {{0, 0}, {200, 0}, {200, 100}, {100, 100}, {100, 200}, {0, 200}};
  const Eigen::Vector2d fan_centre(50, 50);  // sees every edge of the L
  const TriangleMesh prism = Prism(l_shape, 0, 100, 2, &fan_centre);
  EXPECT_TRUE(AnalyzeTopology(prism).IsClosedManifold());
  const Plane plane = Plane::Horizontal(50);
  const Girth girth = MeasureGirth(SliceMesh(prism, plane), plane, {Eigen::Vector3d(50, 50, 50)});
  EXPECT_NEAR(girth.perimeter_mm, 800.0, 1e-9);
  EXPECT_NEAR(girth.girth_mm, 600.0 + 100.0 * std::sqrt(2.0), 1e-9);
  EXPECT_EQ(girth.hull.size(), 5u);
}

TEST(Slice, ContoursAreSelectedByReferencePoint) {
  // A trunk and two arms: three separate contours.
  TriangleMesh mesh = Prism(Ellipse(120, 160, 400), 0, 100);
  Append(mesh, Prism(Ellipse(40, 40, 400, {0, 300}), 0, 100));
  Append(mesh, Prism(Ellipse(40, 40, 400, {0, -300}), 0, 100));
  const Plane plane = Plane::Horizontal(50);
  const std::vector<Contour> contours = SliceMesh(mesh, plane);
  ASSERT_EQ(contours.size(), 3u);
  const int trunk = SelectContour(contours, {0, 0});
  EXPECT_NEAR(std::abs(contours[std::size_t(trunk)].SignedArea()), M_PI * 120 * 160, 300.0);
  // A point on the front surface, or just outside it, still selects the trunk.
  EXPECT_EQ(SelectContour(contours, {125, 0}), trunk);
  const int left_arm = SelectContour(contours, {0, 290});
  EXPECT_NE(left_arm, trunk);
  EXPECT_NEAR(contours[std::size_t(left_arm)].plane_points[0].y(), 300, 41);
  // Two reference points on two contours: the tape goes around both.
  const Girth both = MeasureGirth(contours, plane, {Eigen::Vector3d(0, 300, 50), Eigen::Vector3d(0, -300, 50)});
  EXPECT_EQ(both.selected.size(), 2u);
  EXPECT_NEAR(both.girth_mm, 2 * 600 + 2 * M_PI * 40, 0.05);
  EXPECT_EQ(both.num_contours, 3);
}

TEST(Slice, KeepSideCutsOneThighFromTwoThatTouch) {
  // The outline of two overlapping discs (centres y = +-80, radius 100), as a
  // horizontal slice through two thighs pressed together would give.
  std::vector<Eigen::Vector2d> outline;
  const int n = 36000;
  const double cut = std::acos(0.8);  // where the circles meet, seen from either centre
  for (int i = 0; i < n; ++i) {  // right disc (y < 0), the part outside the left disc
    const double t = M_PI / 2 + cut + (2 * M_PI - 2 * cut) * i / n;
    outline.emplace_back(100 * std::cos(t), -80 + 100 * std::sin(t));
  }
  for (int i = 0; i < n; ++i) {
    const double t = -M_PI / 2 + cut + (2 * M_PI - 2 * cut) * i / n;
    outline.emplace_back(100 * std::cos(t), 80 + 100 * std::sin(t));
  }
  Contour contour;
  for (const auto& p : outline) {
    contour.plane_points.push_back(p);
    contour.points.emplace_back(p.x(), p.y(), 0);
  }
  const Plane plane = Plane::Horizontal(0);
  const Girth right = MeasureGirth({contour}, plane, {Eigen::Vector3d(0, -150, 0)},
                                   {KeepSide{Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitY()}});
  // Kept: the right disc below y = 0, a chord of 2 x 60 mm and an arc of 2 pi - 2 acos(0.8).
  const double expected = 120 + 100 * (2 * M_PI - 2 * cut);
  EXPECT_NEAR(right.girth_mm, expected, 0.01);
  // Without the cut the tape goes around both discs.
  const Girth both = MeasureGirth({contour}, plane, {Eigen::Vector3d(0, -150, 0)});
  EXPECT_NEAR(both.girth_mm, 2 * 160 + 2 * M_PI * 100, 0.01);
}

TEST(Slice, TiltedPlanePerpendicularToACylinderGivesACircle) {
  // A circular cylinder of radius 60 whose axis leans 20 degrees forward (towards
  // +X): the plane perpendicular to the axis cuts a circle; a horizontal plane
  // cuts an ellipse with semi-axes 60 / cos 20 and 60.
  const double tilt = 20 * M_PI / 180;
  TriangleMesh neck = Prism(Ellipse(60, 60, kFine), -100, 100);
  const Eigen::Matrix3d rotation = Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitY()).toRotationMatrix();
  for (auto& v : neck.vertices) v = rotation * v;
  const Eigen::Vector3d axis = rotation * Eigen::Vector3d::UnitZ();
  const Plane perpendicular(Eigen::Vector3d(0, 0, 0) + 10 * axis, axis);
  const std::vector<Contour> circle = SliceMesh(neck, perpendicular);
  ASSERT_EQ(circle.size(), 1u);
  EXPECT_NEAR(circle[0].Perimeter(), 2 * M_PI * 60, 0.01);
  EXPECT_GT(circle[0].SignedArea(), 0);
  const std::vector<Contour> ellipse = SliceMesh(neck, Plane::Horizontal(0));
  ASSERT_EQ(ellipse.size(), 1u);
  EXPECT_NEAR(ellipse[0].Perimeter(), EllipsePerimeter(60 / std::cos(tilt), 60), 0.01);
}

TEST(Slice, OpenMeshesDropChainsThatLeaveTheMesh) {
  TriangleMesh tube = Prism(Ellipse(50, 50, 100), 0, 100);
  tube.faces.resize(tube.faces.size() - 200);  // remove the caps
  SliceStats stats;
  EXPECT_EQ(SliceMesh(tube, Plane::Horizontal(50), &stats).size(), 1u);
  EXPECT_EQ(stats.open_chains, 0);
  // A vertical plane runs off the open ends.
  const auto cut = SliceMesh(tube, Plane(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX()), &stats);
  EXPECT_TRUE(cut.empty());
  EXPECT_EQ(stats.open_chains, 2);
  // Flipped faces are refused.
  TriangleMesh flipped = Prism(Ellipse(50, 50, 100), 0, 100);
  std::swap(flipped.faces[0][1], flipped.faces[0][2]);
  EXPECT_THROW(SliceMesh(flipped, Plane::Horizontal(20)), InputError);
}

TEST(Slice, ABandBetweenPlanesSlicesLikeTheWholeMesh) {
  // A tilted cone-like prism stack: 5 rings, planes oblique to them.
  TriangleMesh mesh = Prism(Ellipse(80, 50, 300), 0, 400, 5);
  for (int r = 0; r < 5; ++r) {
    for (int i = 0; i < 300; ++i) mesh.vertices[std::size_t(r * 300 + i)].head<2>() *= 1.0 - 0.1 * r;
  }
  const Eigen::Vector3d normal = Eigen::Vector3d(0.2, -0.1, 1).normalized();
  const Plane begin(Eigen::Vector3d(0, 0, 120), normal);
  const TriangleMesh band = FacesBetweenPlanes(mesh, begin, 150);
  EXPECT_LT(band.num_faces(), mesh.num_faces());
  EXPECT_LT(band.num_vertices(), mesh.num_vertices());
  for (double d : {0.0, 0.5, 75.0, 149.9, 150.0}) {
    const Plane plane(begin.point + d * normal, normal);
    const std::vector<Contour> whole = SliceMesh(mesh, plane), part = SliceMesh(band, plane);
    ASSERT_EQ(whole.size(), 1u) << d;
    ASSERT_EQ(part.size(), 1u) << d;
    EXPECT_EQ(whole[0].points, part[0].points) << d;
  }
  EXPECT_EQ(FacesBetweenPlanes(mesh, Plane::Horizontal(500), 10).num_faces(), 0);
}

TEST(Polygon, HullAndContainment) {
  const std::vector<Eigen::Vector2d> square = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0.5, 0.5}, {0.5, 0}};
  const auto hull = ConvexHull(square);
  EXPECT_EQ(hull.size(), 4u);
  EXPECT_NEAR(ConvexHullPerimeter(square), 4.0, 1e-12);
  EXPECT_GT(SignedArea(hull), 0);
  EXPECT_TRUE(PolygonContains(Rectangle(0, 0, 1, 1), {0.5, 0.5}));
  EXPECT_FALSE(PolygonContains(Rectangle(0, 0, 1, 1), {1.5, 0.5}));
  EXPECT_NEAR(DistanceToClosedPolyline(Rectangle(0, 0, 1, 1), {1.5, 0.5}), 0.5, 1e-12);
  const auto half = ClipPolygonToHalfPlane(Rectangle(0, 0, 2, 2), {1, 0}, {1, 0});
  EXPECT_NEAR(std::abs(SignedArea(half)), 2.0, 1e-12);
  EXPECT_THROW(Plane(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), InputError);
}

}  // namespace
}  // namespace polescan
