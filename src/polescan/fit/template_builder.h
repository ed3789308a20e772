// Building the body template (body_template.h) from a generated body, in two
// steps around an isotropic remeshing (surface/isotropic_remesh.h, which the
// tool polescan-make-template calls between them):
//
//   const GeneratedBody body = GenerateBody(MedianBody(Sex::kMale));
//   const CutBody cut = CutFeatureCurves(body.mesh, body.landmarks);
//   const RemeshResult even = RemeshIsotropic(cut.mesh, cut.face_patches, {.target_edge_mm = 12});
//   BodyTemplate t = AssembleTemplate(even.mesh, even.face_patches, cut, body.mesh, body.landmarks);
//
// CutFeatureCurves cuts each curve into the mesh exactly: a plane (made from
// the body's landmarks, FeatureCurvePlane) and the one loop of its section
// around a reference point; the faces the loop crosses are split so that the
// loop becomes a chain of mesh edges. The 20 loops cut the surface into 21
// patches. Remeshing keeps patch borders, so AssembleTemplate finds each curve
// again as the border between its two patches, and each patch's region by the
// generator's part labels (the majority of the patch's vertices).
#pragma once

#include <array>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "polescan/fit/body_template.h"
#include "polescan/measure/body_measurements.h"
#include "polescan/measure/slice.h"
#include "polescan/mesh/triangle_mesh.h"

namespace polescan {

struct CurveCut {
  Plane plane;
  Eigen::Vector3d reference = Eigen::Vector3d::Zero();  // a point inside the loop wanted (world)
};

// The plane and loop reference of each curve, from a standing body's
// landmarks (the generator's names: measure/body_measurements.h and
// GeneratedBody::landmarks). InputError naming a missing landmark.
CurveCut FeatureCurvePlane(FeatureCurve curve, const Landmarks& landmarks);

struct CutBody {
  TriangleMesh mesh;                  // the input with the loops cut in (labels carried)
  std::vector<int> face_patches;      // 0..20 per face
  std::vector<BodyPart> patch_regions;  // by patch: majority part label of its vertices
  std::array<std::pair<int, int>, kNumFeatureCurves> curve_patches;  // the two patches of each curve
};

// InputError when a curve's section has no loop near its reference, when the
// loops cross or do not cut the surface into 21 patches, or when the patches'
// regions are not the 15 body parts.
CutBody CutFeatureCurves(const TriangleMesh& labelled_body, const Landmarks& landmarks);

// The template from a remeshed cut body: regions from the patches, curves
// from the patch borders, landmarks as the nearest vertices. Checked
// (CheckBodyTemplate).
BodyTemplate AssembleTemplate(const TriangleMesh& remeshed, const std::vector<int>& face_patches, const CutBody& cut,
                              const Landmarks& landmarks);

}  // namespace polescan
