#include "polescan/measure/slice.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "polescan/util/error.h"

namespace polescan {
namespace {

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

std::uint64_t EdgeKey(int a, int b) {
  const auto lo = std::uint32_t(std::min(a, b)), hi = std::uint32_t(std::max(a, b));
  return (std::uint64_t(lo) << 32) | hi;
}

double DistanceToSegment(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double length2 = ab.squaredNorm();
  const double t = length2 > 0 ? std::clamp((p - a).dot(ab) / length2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

}  // namespace

Plane::Plane(const Eigen::Vector3d& p, const Eigen::Vector3d& n) : point(p) {
  const double length = n.norm();
  if (!(length > 0) || !std::isfinite(length)) throw InputError("plane: normal must be a non-zero finite vector");
  normal = n / length;
}

Eigen::Vector3d Plane::UAxis() const {
  // Project +X unless the normal is close to X (cos 25 deg = 0.906).
  const Eigen::Vector3d seed = std::abs(normal.x()) < 0.906 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  return (seed - seed.dot(normal) * normal).normalized();
}

Eigen::Vector2d Plane::ToPlane(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d d = p - point;
  return Eigen::Vector2d(d.dot(UAxis()), d.dot(VAxis()));
}

double Contour::Perimeter() const { return ClosedPolylineLength(plane_points); }
double Contour::SignedArea() const { return polescan::SignedArea(plane_points); }

std::vector<Contour> SliceMesh(const TriangleMesh& mesh, const Plane& plane, SliceStats* stats) {
  const int nv = mesh.num_vertices();
  std::vector<double> distance(static_cast<std::size_t>(nv));
  for (int v = 0; v < nv; ++v) distance[std::size_t(v)] = plane.SignedDistance(mesh.vertices[std::size_t(v)]);
  auto above = [&](int v) { return distance[std::size_t(v)] >= 0; };

  // One segment per crossing face, from the crossing on one edge to the
  // crossing on another, oriented so that the solid lies to its left seen from
  // the positive side: with the face's corners (a, b, c) counter-clockwise from
  // outside and `a` alone on its side, the segment runs from edge (c, a) to
  // edge (a, b) when `a` is below, and the other way when `a` is above.
  struct Segment {
    std::uint64_t from, to;  // edge keys
    int from_below, from_above, to_below, to_above;
  };
  std::vector<Segment> segments;
  for (const auto& f : mesh.faces) {
    const int count = int(above(f[0])) + int(above(f[1])) + int(above(f[2]));
    if (count == 0 || count == 3) continue;
    const bool lonely_above = count == 1;
    int k = 0;
    while (above(f[std::size_t(k)]) != lonely_above) ++k;
    const int a = f[std::size_t(k)], b = f[std::size_t((k + 1) % 3)], c = f[std::size_t((k + 2) % 3)];
    // For each edge record which end is below and which above.
    const int ab_below = lonely_above ? b : a, ab_above = lonely_above ? a : b;
    const int ca_below = lonely_above ? c : a, ca_above = lonely_above ? a : c;
    if (lonely_above) {
      segments.push_back({EdgeKey(a, b), EdgeKey(c, a), ab_below, ab_above, ca_below, ca_above});
    } else {
      segments.push_back({EdgeKey(c, a), EdgeKey(a, b), ca_below, ca_above, ab_below, ab_above});
    }
  }
  if (stats) *stats = SliceStats{int(segments.size()), 0};

  std::unordered_map<std::uint64_t, int> starting_at;
  starting_at.reserve(segments.size() * 2);
  std::unordered_map<std::uint64_t, int> ending_at;
  ending_at.reserve(segments.size() * 2);
  for (int s = 0; s < int(segments.size()); ++s) {
    if (!starting_at.emplace(segments[std::size_t(s)].from, s).second ||
        !ending_at.emplace(segments[std::size_t(s)].to, s).second) {
      throw InputError("slice: the mesh is not a consistently oriented 2-manifold where the plane cuts it");
    }
  }
  auto crossing = [&](int below, int over) {
    // The same edge always gives the same point, whichever face asks.
    const Eigen::Vector3d& pb = mesh.vertices[std::size_t(below)];
    const Eigen::Vector3d& pa = mesh.vertices[std::size_t(over)];
    const double db = distance[std::size_t(below)], da = distance[std::size_t(over)];
    if (da == 0) return pa;           // a vertex on the plane is its own crossing
    const double t = db / (db - da);  // db < 0 < da
    return Eigen::Vector3d(pb + t * (pa - pb));
  };

  std::vector<char> used(segments.size(), 0);
  std::vector<Contour> contours;
  auto emit = [&](int start, bool open) {
    Contour contour;
    int s = start;
    if (open) contour.points.push_back(crossing(segments[std::size_t(s)].from_below, segments[std::size_t(s)].from_above));
    while (s >= 0 && !used[std::size_t(s)]) {
      used[std::size_t(s)] = 1;
      const Segment& seg = segments[std::size_t(s)];
      contour.points.push_back(crossing(seg.to_below, seg.to_above));
      auto it = starting_at.find(seg.to);
      s = it == starting_at.end() ? -1 : it->second;
    }
    if (open) {
      if (stats) ++stats->open_chains;
      return;
    }
    // Drop consecutive duplicates (a vertex on the plane ends several edges).
    std::vector<Eigen::Vector3d> unique;
    for (const auto& p : contour.points) {
      if (unique.empty() || p != unique.back()) unique.push_back(p);
    }
    while (unique.size() > 1 && unique.front() == unique.back()) unique.pop_back();
    if (unique.size() < 3) return;
    contour.points = std::move(unique);
    for (const auto& p : contour.points) contour.plane_points.push_back(plane.ToPlane(p));
    contours.push_back(std::move(contour));
  };
  // Open chains first, from their first segment (one whose start no segment ends at).
  for (int s = 0; s < int(segments.size()); ++s) {
    if (!ending_at.count(segments[std::size_t(s)].from)) emit(s, true);
  }
  for (int s = 0; s < int(segments.size()); ++s) {
    if (!used[std::size_t(s)]) emit(s, false);
  }
  return contours;
}

TriangleMesh FacesBetweenPlanes(const TriangleMesh& mesh, const Plane& plane, double depth) {
  std::vector<double> distance(mesh.vertices.size());
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) distance[v] = plane.SignedDistance(mesh.vertices[v]);
  std::vector<char> keep(mesh.faces.size());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const auto& face = mesh.faces[f];
    const double d0 = distance[std::size_t(face[0])], d1 = distance[std::size_t(face[1])],
                 d2 = distance[std::size_t(face[2])];
    keep[f] = std::max({d0, d1, d2}) >= 0 && std::min({d0, d1, d2}) <= depth;
  }
  return KeepFaces(mesh, keep);
}

double ClosedPolylineLength(const std::vector<Eigen::Vector2d>& points) {
  double length = 0;
  for (std::size_t i = 0; i < points.size(); ++i) length += (points[(i + 1) % points.size()] - points[i]).norm();
  return length;
}

double SignedArea(const std::vector<Eigen::Vector2d>& points) {
  double twice = 0;
  for (std::size_t i = 0; i < points.size(); ++i) twice += Cross(points[i], points[(i + 1) % points.size()]);
  return 0.5 * twice;
}

std::vector<Eigen::Vector2d> ConvexHull(std::vector<Eigen::Vector2d> points) {
  std::sort(points.begin(), points.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  points.erase(std::unique(points.begin(), points.end()), points.end());
  if (points.size() < 3) return points;
  std::vector<Eigen::Vector2d> hull(2 * points.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {  // lower hull
    while (k >= 2 && Cross(hull[k - 1] - hull[k - 2], points[i] - hull[k - 2]) <= 0) --k;
    hull[k++] = points[i];
  }
  for (std::size_t i = points.size() - 1, lower = k + 1; i-- > 0;) {  // upper hull
    while (k >= lower && Cross(hull[k - 1] - hull[k - 2], points[i] - hull[k - 2]) <= 0) --k;
    hull[k++] = points[i];
  }
  hull.resize(k - 1);  // the last point repeats the first
  return hull;
}

double ConvexHullPerimeter(const std::vector<Eigen::Vector2d>& points) {
  return ClosedPolylineLength(ConvexHull(points));
}

bool PolygonContains(const std::vector<Eigen::Vector2d>& polygon, const Eigen::Vector2d& p) {
  bool inside = false;
  for (std::size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
    const Eigen::Vector2d& a = polygon[i];
    const Eigen::Vector2d& b = polygon[j];
    if ((a.y() > p.y()) != (b.y() > p.y())) {
      const double x = a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      if (p.x() < x) inside = !inside;
    }
  }
  return inside;
}

double DistanceToClosedPolyline(const std::vector<Eigen::Vector2d>& polygon, const Eigen::Vector2d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    best = std::min(best, DistanceToSegment(p, polygon[i], polygon[(i + 1) % polygon.size()]));
  }
  return best;
}

std::vector<Eigen::Vector2d> ClipPolygonToHalfPlane(const std::vector<Eigen::Vector2d>& polygon,
                                                    const Eigen::Vector2d& origin, const Eigen::Vector2d& normal) {
  std::vector<Eigen::Vector2d> kept;
  const std::size_t n = polygon.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d& a = polygon[i];
    const Eigen::Vector2d& b = polygon[(i + 1) % n];
    const double da = (a - origin).dot(normal), db = (b - origin).dot(normal);
    if (da <= 0) kept.push_back(a);
    if ((da <= 0) != (db <= 0)) kept.push_back(a + (da / (da - db)) * (b - a));
  }
  return kept;
}

int SelectContour(const std::vector<Contour>& contours, const Eigen::Vector2d& reference) {
  int enclosing = -1, nearest = -1;
  double enclosing_area = std::numeric_limits<double>::infinity();
  double nearest_distance = std::numeric_limits<double>::infinity();
  for (int i = 0; i < int(contours.size()); ++i) {
    const auto& points = contours[std::size_t(i)].plane_points;
    if (PolygonContains(points, reference)) {
      const double area = std::abs(SignedArea(points));
      if (area < enclosing_area) {
        enclosing_area = area;
        enclosing = i;
      }
    }
    const double distance = DistanceToClosedPolyline(points, reference);
    if (distance < nearest_distance) {
      nearest_distance = distance;
      nearest = i;
    }
  }
  return enclosing >= 0 ? enclosing : nearest;
}

Girth MeasureGirth(std::vector<Contour> contours, const Plane& plane, const std::vector<Eigen::Vector3d>& reference_points,
                   const std::vector<KeepSide>& keep, const std::string& what) {
  Girth girth;
  girth.num_contours = int(contours.size());
  if (contours.empty()) throw InputError(what + ": the measuring plane does not cut the surface");
  if (reference_points.empty()) throw InputError(what + ": no reference point");
  for (const auto& r : reference_points) {
    const int index = SelectContour(contours, plane.ToPlane(r));
    if (std::find(girth.selected.begin(), girth.selected.end(), index) == girth.selected.end()) {
      girth.selected.push_back(index);
    }
  }
  std::sort(girth.selected.begin(), girth.selected.end());
  // Each keep plane as a line in plane coordinates: the trace of the plane
  // through keep.point with normal keep.normal, i.e. the in-plane part of the normal.
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> lines;
  for (const KeepSide& k : keep) {
    const Eigen::Vector2d normal(k.normal.dot(plane.UAxis()), k.normal.dot(plane.VAxis()));
    if (normal.norm() < 1e-9) throw InputError(what + ": a keep-side plane is parallel to the measuring plane");
    lines.emplace_back(plane.ToPlane(k.point), normal);
  }
  std::vector<Eigen::Vector2d> points;
  for (int index : girth.selected) {
    const Contour& c = contours[std::size_t(index)];
    girth.perimeter_mm += c.Perimeter();
    std::vector<Eigen::Vector2d> kept = c.plane_points;
    for (const auto& [origin, normal] : lines) kept = ClipPolygonToHalfPlane(kept, origin, normal);
    points.insert(points.end(), kept.begin(), kept.end());
  }
  if (points.size() < 3) throw InputError(what + ": nothing of the selected contour lies on the kept side");
  girth.kept = points;
  girth.plane = plane;
  girth.hull = ConvexHull(std::move(points));
  girth.girth_mm = ClosedPolylineLength(girth.hull);
  girth.contours = std::move(contours);
  return girth;
}

}  // namespace polescan
