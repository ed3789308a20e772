// The body template: a closed, evenly meshed body in the A-pose whose every
// vertex knows its region (body/body_parts.h) and which of the 20 feature
// curves it lies on. polescan-fit-model deforms it onto a scan; the regions
// and curves travel with the vertices. format/template.md is the file spec.
//
//   const BodyTemplate t = ReadBodyTemplate("datasets/templates/body_template.ply");
//   t.mesh.vertex_labels[v]           // BodyPart of vertex v
//   t.mesh.vertex_curves[v] >> c & 1  // on curve c (FeatureCurve)
//   t.curve_loops[c]                  // curve c as a closed loop of vertex indices
//
// Curves 0-13 are the region boundaries (each separates two regions), 14-19
// the measurement levels inside the torso and thighs. A vertex on a boundary
// belongs to the region of lower id of the two.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "polescan/body/body_parts.h"
#include "polescan/mesh/triangle_mesh.h"

namespace polescan {

enum FeatureCurve : int {
  kCurveHeadNeck = 0,        // head | neck: under the chin, parallel to the neck tape plane
  kCurveNeckBase = 1,        // neck | torso: through cervicale and suprasternale
  kCurveArmscyeLeft = 2,     // torso | upper arm: through acromion and axilla
  kCurveArmscyeRight = 3,
  kCurveElbowLeft = 4,       // upper arm | forearm: through radiale, across the arm
  kCurveElbowRight = 5,
  kCurveWristLeft = 6,       // forearm | hand: through stylion, across the forearm
  kCurveWristRight = 7,
  kCurveThighTopLeft = 8,    // torso | thigh: from just below the crotch rising outwards at 10 degrees
  kCurveThighTopRight = 9,
  kCurveKneeLeft = 10,       // thigh | shank: through the knee landmark, across the leg
  kCurveKneeRight = 11,
  kCurveAnkleLeft = 12,      // shank | foot: above the lateral malleolus, across the leg
  kCurveAnkleRight = 13,
  kCurveChest = 14,          // torso: horizontal at the chest (bust) points
  kCurveUnderBust = 15,      // torso: horizontal, a third of the way from chest to waist
  kCurveWaist = 16,          // torso: horizontal through the omphalion
  kCurveHip = 17,            // torso: horizontal through the buttock point
  kCurveThighLeft = 18,      // thigh: horizontal through the gluteal furrow
  kCurveThighRight = 19,
  kNumFeatureCurves = 20,
};

// "head_neck", "neck_base", ..., "thigh_right"; index = FeatureCurve.
const std::vector<std::string>& FeatureCurveNames();

// The regions a curve lies between (boundaries) or inside (levels: both the same).
struct CurveRegions {
  BodyPart first = kPartTorso, second = kPartTorso;  // first has the lower id
};
const std::array<CurveRegions, kNumFeatureCurves>& FeatureCurveRegions();

struct BodyTemplate {
  // Closed 2-manifold; vertex_labels: BodyPart; vertex_curves: FeatureCurve bits.
  TriangleMesh mesh;
  // Each curve as a closed loop of vertex indices, in order along the curve.
  std::array<std::vector<int>, kNumFeatureCurves> curve_loops;
  // Landmarks of the body the template was made from, as template vertex indices.
  std::map<std::string, int> landmark_vertices;
  nlohmann::json source;  // how it was made (generator, parameters, remeshing), from the sidecar
};

// Checks everything format/template.md promises (closed manifold, labels and
// curve bits on every vertex agreeing with the loops, every region present,
// every curve a simple closed loop of mesh edges that splits the surface in two,
// with its regions on either side); InputError naming `what` and the field.
void CheckBodyTemplate(const BodyTemplate& body_template, const std::string& what);

// TEMPLATE.ply plus its sidecar TEMPLATE.json (curve and region names, the
// curve loops, landmark vertices, source); checked as above.
BodyTemplate ReadBodyTemplate(const std::string& ply_path);
void WriteBodyTemplate(const std::string& ply_path, const BodyTemplate& body_template, const std::string& comment);

// Face colours for pictures of a template or fit (simulate/mesh_views.h):
// each region its colour (left and right alike), faces with an edge on a
// curve black, and, when the mesh has support flags, faces with an
// unsupported vertex (the fit bridged a hole) grey.
std::vector<std::array<std::uint8_t, 3>> RegionFaceColours(const TriangleMesh& mesh);

// The sidecar's path: body_template.ply -> body_template.json.
std::string TemplateSidecarPath(const std::string& ply_path);

}  // namespace polescan
