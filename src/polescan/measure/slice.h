// Plane slices of triangle meshes, and the tape-measure geometry on them.
//
//   const Plane plane = Plane::Horizontal(1050.0);            // z = 1050 mm
//   const std::vector<Contour> contours = SliceMesh(mesh, plane);
//   const Girth waist = MeasureGirth(contours, plane, {omphalion});
//   // waist.girth_mm: perimeter of the convex hull of the contour around the
//   // omphalion, i.e. what a tape pulled taut around the trunk reads.
//
// A plane is a point and a unit normal. Its 2D coordinates (u, v) satisfy
// u x v = normal, so counter-clockwise in (u, v) is counter-clockwise seen from
// the side the normal points to. A horizontal plane (normal +Z) has u = +X and
// v = +Y: plane coordinates are world x and y.
//
// Meshes must be consistently oriented 2-manifolds (every edge shared by two
// faces traversed in opposite directions) where the plane cuts them, with
// faces counter-clockwise seen from outside. Then every contour is closed, and
// outer boundaries run counter-clockwise (positive area), holes clockwise.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "polescan/mesh/triangle_mesh.h"

namespace polescan {

struct Plane {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit

  Plane() = default;
  // `normal` need not be unit; it is normalised (InputError when it is zero).
  Plane(const Eigen::Vector3d& point, const Eigen::Vector3d& normal);
  static Plane Horizontal(double z_mm) { return Plane(Eigen::Vector3d(0, 0, z_mm), Eigen::Vector3d::UnitZ()); }

  double SignedDistance(const Eigen::Vector3d& p) const { return normal.dot(p - point); }
  // In-plane axes: u is +X projected into the plane (+Y when the normal is
  // within 25 degrees of X), v = normal x u.
  Eigen::Vector3d UAxis() const;
  Eigen::Vector3d VAxis() const { return normal.cross(UAxis()); }
  // Plane coordinates of the orthogonal projection of p.
  Eigen::Vector2d ToPlane(const Eigen::Vector3d& p) const;
};

struct Contour {
  // A closed polyline: the last point joins the first (it is not repeated).
  // Consecutive duplicate points (from vertices lying on the plane) are removed.
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector2d> plane_points;  // the same points in plane coordinates
  double Perimeter() const;
  double SignedArea() const;  // in the plane, mm^2; > 0 counter-clockwise
};

struct SliceStats {
  int crossing_faces = 0;  // faces with vertices on both sides of the plane
  int open_chains = 0;     // chains that ran into a mesh boundary (dropped)
};

// The closed contours where `plane` cuts `mesh`. A vertex exactly on the plane
// counts as lying on its positive side, so a plane through vertices, edges or
// whole faces still gives closed, non-degenerate chains (a face lying in the
// plane contributes nothing; its neighbours do). On an open mesh, chains that
// reach a boundary are dropped and counted in `stats`. Throws InputError when
// the mesh is not a consistently oriented manifold along the cut.
std::vector<Contour> SliceMesh(const TriangleMesh& mesh, const Plane& plane, SliceStats* stats = nullptr);

// The faces of `mesh` that reach signed distances in [0, depth] from `plane`
// (every face that a parallel plane at such a distance cuts), in their order,
// with their vertices numbered in order of first use. Slicing it at a parallel
// plane in that range gives the contours of SliceMesh(mesh, ...), point for
// point, at a fraction of the cost when many parallel planes are cut.
TriangleMesh FacesBetweenPlanes(const TriangleMesh& mesh, const Plane& plane, double depth);

// ---- 2D polygon geometry (plane coordinates, mm) ----

// Length of a closed polyline.
double ClosedPolylineLength(const std::vector<Eigen::Vector2d>& points);
// Shoelace area, > 0 for counter-clockwise.
double SignedArea(const std::vector<Eigen::Vector2d>& points);
// Convex hull, counter-clockwise, without collinear points (Andrew's monotone chain).
std::vector<Eigen::Vector2d> ConvexHull(std::vector<Eigen::Vector2d> points);
// Perimeter of the convex hull of the points: the length of a taut tape around them.
double ConvexHullPerimeter(const std::vector<Eigen::Vector2d>& points);
// Even-odd rule; points on the boundary may go either way.
bool PolygonContains(const std::vector<Eigen::Vector2d>& polygon, const Eigen::Vector2d& point);
double DistanceToClosedPolyline(const std::vector<Eigen::Vector2d>& polygon, const Eigen::Vector2d& point);
// The part of a closed polygon with (p - origin) . normal <= 0 (Sutherland-Hodgman
// against one line). For a non-convex polygon the result may run back and forth
// along the line, but its convex hull is the hull of the kept region.
std::vector<Eigen::Vector2d> ClipPolygonToHalfPlane(const std::vector<Eigen::Vector2d>& polygon,
                                                    const Eigen::Vector2d& origin, const Eigen::Vector2d& normal);

// ---- girths ----

// The contour a reference point (plane coordinates) belongs to: the innermost
// contour that encloses it, else the nearest one. -1 when there are no contours.
int SelectContour(const std::vector<Contour>& contours, const Eigen::Vector2d& reference);

// A half-plane of the slice to keep, in world terms: points with
// (p - point) . normal <= 0 (used to cut one thigh from two that touch).
struct KeepSide {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitY();
};

struct Girth {
  double girth_mm = 0;       // perimeter of the convex hull of the selected contours (the tape)
  double perimeter_mm = 0;   // sum of the selected contours' own perimeters (skin length, follows concavities)
  int num_contours = 0;      // closed contours in the whole slice
  std::vector<int> selected; // indices of the selected contours, ascending
  std::vector<Eigen::Vector2d> hull;  // the tape's path, plane coordinates, counter-clockwise
  std::vector<Eigen::Vector2d> kept;  // the selected contours' points on the kept sides (plane coordinates)
  Plane plane;                        // the measuring plane
  std::vector<Contour> contours;      // the whole slice
};

// Girth as a tape measure takes it: select the contour of each reference point
// (world points, projected into the plane; several points may select the same
// contour), keep the side of each `keep` plane (none: everything), and return
// the perimeter of the convex hull of what is left. Throws InputError naming
// `what` when the slice is empty or nothing is left.
Girth MeasureGirth(std::vector<Contour> contours, const Plane& plane,
                   const std::vector<Eigen::Vector3d>& reference_points, const std::vector<KeepSide>& keep = {},
                   const std::string& what = "girth");

}  // namespace polescan
