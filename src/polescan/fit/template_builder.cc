#include "polescan/fit/template_builder.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <set>
#include <string>
#include <unordered_map>

#include "polescan/mesh/face_components.h"
#include "polescan/util/error.h"

namespace polescan {
namespace {

const Eigen::Vector3d& Need(const Landmarks& landmarks, const std::string& name) {
  return RequireLandmark(landmarks, name);
}

// A direction in the frontal (y-z) plane: the A-pose puts the limbs there.
Eigen::Vector3d Frontal(Eigen::Vector3d d) {
  d.x() = 0;
  if (d.norm() < 1e-9) throw InputError("landmarks: a limb axis has no frontal component");
  return d.normalized();
}

// One closed loop of the plane section: the crossed edges in order (each as
// its two vertices, the first on the negative side) and the faces between them.
struct SectionLoop {
  std::vector<std::pair<int, int>> edges;
  std::vector<int> faces;
  Contour contour;
};

std::vector<SectionLoop> SectionLoops(const TriangleMesh& mesh, const Plane& plane, const std::vector<double>& side) {
  // Crossed edges -> the faces they border.
  std::unordered_map<std::uint64_t, std::vector<int>> edge_faces;
  std::vector<int> crossing;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const auto& t = mesh.faces[std::size_t(f)];
    int positive = 0;
    for (int v : t) positive += side[std::size_t(v)] > 0 ? 1 : 0;
    if (positive == 0 || positive == 3) continue;
    crossing.push_back(f);
    for (int k = 0; k < 3; ++k) {
      const int a = t[std::size_t(k)], b = t[std::size_t((k + 1) % 3)];
      if ((side[std::size_t(a)] > 0) != (side[std::size_t(b)] > 0)) edge_faces[EdgeKey(a, b)].push_back(f);
    }
  }
  std::set<int> unvisited(crossing.begin(), crossing.end());
  std::vector<SectionLoop> loops;
  while (!unvisited.empty()) {
    SectionLoop loop;
    int face = *unvisited.begin();
    std::uint64_t came_from = 0;
    bool first = true;
    while (unvisited.erase(face)) {
      loop.faces.push_back(face);
      const auto& t = mesh.faces[std::size_t(face)];
      // The face's two crossed edges; leave by the one we did not come in by.
      std::uint64_t next = 0;
      std::pair<int, int> next_edge;
      for (int k = 0; k < 3; ++k) {
        const int a = t[std::size_t(k)], b = t[std::size_t((k + 1) % 3)];
        if ((side[std::size_t(a)] > 0) == (side[std::size_t(b)] > 0)) continue;
        const std::uint64_t key = EdgeKey(a, b);
        if (!first && key == came_from) continue;
        next = key;
        next_edge = side[std::size_t(a)] > 0 ? std::make_pair(b, a) : std::make_pair(a, b);
        if (!first) break;
      }
      first = false;
      loop.edges.push_back(next_edge);
      const std::vector<int>& faces = edge_faces.at(next);
      if (faces.size() != 2) throw InputError("template: the section crosses a non-manifold edge");
      face = faces[0] == face ? faces[1] : faces[0];
      came_from = next;
    }
    for (const auto& [a, b] : loop.edges) {
      const Eigen::Vector3d& p = mesh.vertices[std::size_t(a)];
      const Eigen::Vector3d& q = mesh.vertices[std::size_t(b)];
      const double t = side[std::size_t(a)] / (side[std::size_t(a)] - side[std::size_t(b)]);
      loop.contour.points.push_back(p + t * (q - p));
      loop.contour.plane_points.push_back(plane.ToPlane(loop.contour.points.back()));
    }
    loops.push_back(std::move(loop));
  }
  return loops;
}

// Splits the faces of `loop` so that the loop runs along new vertices and
// edges; returns the new vertices in loop order.
std::vector<int> CutLoop(TriangleMesh* mesh, const SectionLoop& loop, const std::vector<double>& side) {
  std::unordered_map<std::uint64_t, int> new_vertex;
  std::vector<int> chain;
  for (std::size_t i = 0; i < loop.edges.size(); ++i) {
    const auto [a, b] = loop.edges[i];
    const int index = mesh->num_vertices();
    mesh->vertices.push_back(loop.contour.points[i]);
    // The new vertex takes the label of the endpoint nearer the plane.
    if (!mesh->vertex_labels.empty()) {
      const bool a_nearer = std::abs(side[std::size_t(a)]) <= std::abs(side[std::size_t(b)]);
      mesh->vertex_labels.push_back(mesh->vertex_labels[std::size_t(a_nearer ? a : b)]);
    }
    new_vertex[EdgeKey(a, b)] = index;
    chain.push_back(index);
  }
  for (int f : loop.faces) {
    const std::array<int, 3> t = mesh->faces[std::size_t(f)];
    // The lone vertex: the one on the side the other two are not.
    int lone = 0;
    for (int k = 0; k < 3; ++k) {
      const bool s = side[std::size_t(t[std::size_t(k)])] > 0;
      if (s != (side[std::size_t(t[std::size_t((k + 1) % 3)])] > 0) &&
          s != (side[std::size_t(t[std::size_t((k + 2) % 3)])] > 0)) {
        lone = k;
      }
    }
    const int p = t[std::size_t(lone)], q = t[std::size_t((lone + 1) % 3)], r = t[std::size_t((lone + 2) % 3)];
    const int m1 = new_vertex.at(EdgeKey(p, q)), m2 = new_vertex.at(EdgeKey(r, p));
    mesh->faces[std::size_t(f)] = {p, m1, m2};
    mesh->faces.push_back({m1, q, r});
    mesh->faces.push_back({m1, r, m2});
  }
  if (!mesh->vertex_zones.empty()) mesh->vertex_zones.resize(mesh->vertices.size(), 0);
  return chain;
}

}  // namespace

CurveCut FeatureCurvePlane(FeatureCurve curve, const Landmarks& l) {
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ(), x = Eigen::Vector3d::UnitX();
  const int side = (curve >= kCurveArmscyeLeft && curve <= kCurveAnkleRight) ? (curve % 2 == 0 ? +1 : -1)
                   : curve == kCurveThighLeft                                  ? +1
                                                                               : -1;
  const std::string s = side > 0 ? "_left" : "_right";
  const Eigen::Vector3d lateral = Frontal(Need(l, kLandmarkAcromionLeft) - Need(l, kLandmarkAcromionRight));
  CurveCut cut;
  switch (curve) {
    case kCurveHeadNeck: {
      // Parallel to the neck tape plane, through the point under the chin.
      const Plane neck = NeckGirthPlane(l);
      cut.plane = Plane(Need(l, "submental"), neck.normal.z() > 0 ? neck.normal : -neck.normal);
      cut.reference = 0.5 * (Need(l, kLandmarkNeckFront) + Need(l, kLandmarkNeckBack));
      break;
    }
    case kCurveNeckBase: {
      const Eigen::Vector3d c = Need(l, "cervicale"), j = Need(l, "suprasternale");
      Eigen::Vector3d n = (j - c).cross(lateral);
      if (n.z() < 0) n = -n;
      cut.plane = Plane(0.5 * (c + j), n);
      cut.reference = 0.5 * (c + j);
      break;
    }
    case kCurveArmscyeLeft:
    case kCurveArmscyeRight: {
      // Through the acromion and a point just outside the armpit, containing
      // the front-back axis.
      const Eigen::Vector3d a = Need(l, "acromion" + s);
      const Eigen::Vector3d b = Need(l, "axilla" + s) + Eigen::Vector3d(0, side * 12.0, 6.0);
      Eigen::Vector3d n = x.cross(a - b);
      if (n.y() * side < 0) n = -n;
      cut.plane = Plane(0.5 * (a + b), n);
      cut.reference = 0.5 * (a + b);
      break;
    }
    case kCurveElbowLeft:
    case kCurveElbowRight:
    case kCurveWristLeft:
    case kCurveWristRight: {
      const Eigen::Vector3d axis = Frontal(Need(l, "stylion" + s) - Need(l, "acromion" + s));
      const bool elbow = curve == kCurveElbowLeft || curve == kCurveElbowRight;
      const Eigen::Vector3d p = Need(l, (elbow ? "radiale" : "stylion") + s);
      cut.plane = Plane(p, axis);
      cut.reference = p;
      break;
    }
    case kCurveThighTopLeft:
    case kCurveThighTopRight: {
      // From just below the crotch, rising outwards at 10 degrees (the hip
      // level is only a few centimetres above the crotch).
      const Eigen::Vector3d c = Need(l, kLandmarkCrotch) - 8.0 * up;
      const double angle = 10.0 * M_PI / 180.0;
      cut.plane = Plane(c, Eigen::Vector3d(0, -side * std::sin(angle), std::cos(angle)));
      cut.reference = c + Eigen::Vector3d(0, side * 80.0, 80.0 * std::tan(angle));
      break;
    }
    case kCurveKneeLeft:
    case kCurveKneeRight:
    case kCurveAnkleLeft:
    case kCurveAnkleRight: {
      const Eigen::Vector3d knee = Need(l, "knee" + s), ankle = Need(l, "lateral_malleolus" + s);
      const Eigen::Vector3d axis = Frontal(knee - ankle);
      const bool at_knee = curve == kCurveKneeLeft || curve == kCurveKneeRight;
      const Eigen::Vector3d p = at_knee ? knee : ankle + 20.0 * axis;
      cut.plane = Plane(p, axis);
      cut.reference = p;
      break;
    }
    case kCurveChest:
    case kCurveUnderBust: {
      const double z_chest = 0.5 * (Need(l, kLandmarkChestPointLeft).z() + Need(l, kLandmarkChestPointRight).z());
      const double z_waist = Need(l, kLandmarkOmphalion).z();
      const double z = curve == kCurveChest ? z_chest : z_chest - (z_chest - z_waist) / 3.0;
      cut.plane = Plane::Horizontal(z);
      const Eigen::Vector3d front = 0.5 * (Need(l, kLandmarkChestPointLeft) + Need(l, kLandmarkChestPointRight));
      cut.reference = Eigen::Vector3d(front.x() - 80.0, front.y(), z);
      break;
    }
    case kCurveWaist: {
      const Eigen::Vector3d o = Need(l, kLandmarkOmphalion);
      cut.plane = Plane::Horizontal(o.z());
      cut.reference = o - 80.0 * x;
      break;
    }
    case kCurveHip: {
      const Eigen::Vector3d b = Need(l, kLandmarkButtockPoint);
      cut.plane = Plane::Horizontal(b.z());
      cut.reference = Eigen::Vector3d(b.x() + 80.0, 0, b.z());
      break;
    }
    case kCurveThighLeft:
    case kCurveThighRight: {
      const Eigen::Vector3d g = Need(l, "gluteal_furrow" + s);
      cut.plane = Plane::Horizontal(g.z());
      cut.reference = g + 60.0 * x;
      break;
    }
    default:
      throw InternalError("template: no such curve " + std::to_string(int(curve)));
  }
  return cut;
}

CutBody CutFeatureCurves(const TriangleMesh& labelled_body, const Landmarks& landmarks) {
  if (labelled_body.vertex_labels.size() != labelled_body.vertices.size()) {
    throw InputError("template: the body has no part labels");
  }
  CutBody out;
  out.mesh = labelled_body;
  out.mesh.vertex_zones.clear();
  std::set<std::uint64_t> curve_edges;
  std::array<std::uint64_t, kNumFeatureCurves> curve_edge{};  // one edge of each curve
  for (int c = 0; c < kNumFeatureCurves; ++c) {
    const std::string name = FeatureCurveNames()[std::size_t(c)];
    const CurveCut cut = FeatureCurvePlane(FeatureCurve(c), landmarks);
    // Every vertex strictly on one side: one within 1e-6 mm of the plane moves off it.
    std::vector<double> side(out.mesh.vertices.size());
    for (std::size_t v = 0; v < side.size(); ++v) {
      const double d = cut.plane.SignedDistance(out.mesh.vertices[v]);
      side[v] = std::abs(d) < 1e-6 ? 1e-6 : d;
    }
    std::vector<SectionLoop> loops = SectionLoops(out.mesh, cut.plane, side);
    std::vector<Contour> contours;
    for (const SectionLoop& loop : loops) contours.push_back(loop.contour);
    const int chosen = SelectContour(contours, cut.plane.ToPlane(cut.reference));
    if (chosen < 0) throw InputError("template: curve " + name + ": the plane misses the body");
    const SectionLoop& loop = loops[std::size_t(chosen)];
    const double miss = DistanceToClosedPolyline(loop.contour.plane_points, cut.plane.ToPlane(cut.reference));
    if (!PolygonContains(loop.contour.plane_points, cut.plane.ToPlane(cut.reference)) && miss > 5.0) {
      throw InputError("template: curve " + name + ": no loop around its reference point");
    }
    for (const auto& [a, b] : loop.edges) {
      if (curve_edges.count(EdgeKey(a, b))) throw InputError("template: curve " + name + " crosses another curve");
    }
    const std::vector<int> chain = CutLoop(&out.mesh, loop, side);
    for (std::size_t i = 0; i < chain.size(); ++i) curve_edges.insert(EdgeKey(chain[i], chain[(i + 1) % chain.size()]));
    curve_edge[std::size_t(c)] = EdgeKey(chain[0], chain[1]);
  }
  int patches = 0;
  out.face_patches = FaceComponents(out.mesh, curve_edges, &patches);
  if (patches != kNumFeatureCurves + 1) {
    throw InputError("template: the curves cut the surface into " + std::to_string(patches) + " patches, not 21");
  }
  // Regions: each patch's majority part label.
  std::vector<std::map<int, int>> votes(static_cast<std::size_t>(patches));
  for (int f = 0; f < out.mesh.num_faces(); ++f) {
    for (int v : out.mesh.faces[std::size_t(f)]) ++votes[std::size_t(out.face_patches[std::size_t(f)])][out.mesh.vertex_labels[std::size_t(v)]];
  }
  for (const auto& patch_votes : votes) {
    const auto best = std::max_element(patch_votes.begin(), patch_votes.end(),
                                       [](const auto& a, const auto& b) { return a.second < b.second; });
    out.patch_regions.push_back(BodyPart(best->first));
  }
  // Each curve's two patches: the faces on one of its edges.
  for (int c = 0; c < kNumFeatureCurves; ++c) {
    std::vector<int> sides;
    for (int f = 0; f < out.mesh.num_faces(); ++f) {
      const auto& t = out.mesh.faces[std::size_t(f)];
      for (int k = 0; k < 3; ++k) {
        if (EdgeKey(t[std::size_t(k)], t[std::size_t((k + 1) % 3)]) == curve_edge[std::size_t(c)]) {
          sides.push_back(out.face_patches[std::size_t(f)]);
        }
      }
    }
    if (sides.size() != 2 || sides[0] == sides[1]) throw InternalError("template: a curve edge is not between two patches");
    out.curve_patches[std::size_t(c)] = {std::min(sides[0], sides[1]), std::max(sides[0], sides[1])};
    const CurveRegions expected = FeatureCurveRegions()[std::size_t(c)];
    const std::set<int> got = {out.patch_regions[std::size_t(sides[0])], out.patch_regions[std::size_t(sides[1])]};
    if (got != std::set<int>{expected.first, expected.second}) {
      throw InputError("template: curve " + FeatureCurveNames()[std::size_t(c)] + ": lies between " +
                       BodyPartNames()[std::size_t(*got.begin())] + " and " + BodyPartNames()[std::size_t(*got.rbegin())]);
    }
  }
  return out;
}

BodyTemplate AssembleTemplate(const TriangleMesh& remeshed, const std::vector<int>& face_patches, const CutBody& cut,
                              const Landmarks& landmarks) {
  if (face_patches.size() != remeshed.faces.size()) throw InputError("template: face_patches: one per face expected");
  BodyTemplate out;
  out.mesh.vertices = remeshed.vertices;
  out.mesh.faces = remeshed.faces;
  const std::size_t n = remeshed.vertices.size();
  // A vertex's region: the lowest region id of its faces' patches.
  out.mesh.vertex_labels.assign(n, kNumBodyParts);
  for (std::size_t f = 0; f < remeshed.faces.size(); ++f) {
    const int region = cut.patch_regions.at(std::size_t(face_patches[f]));
    for (int v : remeshed.faces[f]) out.mesh.vertex_labels[std::size_t(v)] = std::min(out.mesh.vertex_labels[std::size_t(v)], region);
  }
  // Curve edges: between faces of the curve's two patches.
  std::unordered_map<std::uint64_t, std::vector<int>> edge_faces;
  for (int f = 0; f < remeshed.num_faces(); ++f) {
    const auto& t = remeshed.faces[std::size_t(f)];
    for (int k = 0; k < 3; ++k) edge_faces[EdgeKey(t[std::size_t(k)], t[std::size_t((k + 1) % 3)])].push_back(f);
  }
  std::map<std::pair<int, int>, int> curve_of;
  for (int c = 0; c < kNumFeatureCurves; ++c) curve_of[cut.curve_patches[std::size_t(c)]] = c;
  std::array<std::vector<std::pair<int, int>>, kNumFeatureCurves> edges;
  // Walk faces in order so the loops come out the same every time.
  for (int f = 0; f < remeshed.num_faces(); ++f) {
    const auto& t = remeshed.faces[std::size_t(f)];
    for (int k = 0; k < 3; ++k) {
      const int a = t[std::size_t(k)], b = t[std::size_t((k + 1) % 3)];
      const std::vector<int>& faces = edge_faces.at(EdgeKey(a, b));
      if (faces.size() != 2) throw InputError("template: remeshed surface is not manifold");
      const int g = faces[0] == f ? faces[1] : faces[0];
      const int pf = face_patches[std::size_t(f)], pg = face_patches[std::size_t(g)];
      if (pf == pg) continue;
      const auto it = curve_of.find({std::min(pf, pg), std::max(pf, pg)});
      if (it == curve_of.end()) throw InputError("template: remeshing joined patches that share no curve");
      // Keep each edge once, directed as face f traverses it, f on the lower patch.
      if (pf < pg) edges[std::size_t(it->second)].push_back({a, b});
    }
  }
  out.mesh.vertex_curves.assign(n, 0);
  for (int c = 0; c < kNumFeatureCurves; ++c) {
    std::unordered_map<int, int> next;
    for (const auto& [a, b] : edges[std::size_t(c)]) {
      if (!next.emplace(a, b).second) throw InputError("template: curve " + FeatureCurveNames()[std::size_t(c)] + " branches");
    }
    if (edges[std::size_t(c)].empty()) throw InputError("template: curve " + FeatureCurveNames()[std::size_t(c)] + " vanished");
    // Start at the smallest vertex index.
    int start = std::numeric_limits<int>::max();
    for (const auto& [a, b] : edges[std::size_t(c)]) start = std::min(start, a);
    std::vector<int>& loop = out.curve_loops[std::size_t(c)];
    int v = start;
    do {
      loop.push_back(v);
      out.mesh.vertex_curves[std::size_t(v)] |= 1u << c;
      const auto it = next.find(v);
      if (it == next.end()) throw InputError("template: curve " + FeatureCurveNames()[std::size_t(c)] + " is open");
      v = it->second;
    } while (v != start && loop.size() <= next.size());
    if (loop.size() != next.size()) {
      throw InputError("template: curve " + FeatureCurveNames()[std::size_t(c)] + " is more than one loop");
    }
  }
  for (const auto& [name, p] : landmarks) {
    int best = 0;
    double best_d = std::numeric_limits<double>::infinity();
    for (std::size_t v = 0; v < n; ++v) {
      const double d = (remeshed.vertices[v] - p).squaredNorm();
      if (d < best_d) best_d = d, best = int(v);
    }
    out.landmark_vertices[name] = best;
  }
  CheckBodyTemplate(out, "template");
  return out;
}

}  // namespace polescan
