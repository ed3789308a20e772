// The parametric body generator: a closed, smooth, human-shaped surface in an
// A-pose whose measurements match the requested targets.
//
//   const GeneratedBody body = GenerateBody(MedianBody(Sex::kFemale));
//   WritePly("body.ply", body.mesh);
//   // body.measured_mm["waist_girth"] is within tolerance_mm of body.targets_mm["waist_girth"]
//
// The surface is the zero set of a smooth union of a lofted trunk (superellipse
// sections between landmark levels), tapered segments for neck, face, limbs,
// hands, feet and bust, and ellipsoids for cranium, ears and buttocks
// (body_shape.h), meshed by marching tetrahedra on a lattice of grid_mm cells
// (marching_tetrahedra.h). The generator measures its own mesh with the
// project's definitions (measure/body_measurements.h) and adjusts one control
// per target (stature: head top; crotch height: trunk bottom and hip joints;
// girths: section scales; arm length: segment lengths; shoulder breadth:
// acromion spacing), a quasi-Newton iteration (Broyden) that learns how the
// controls interact, until every target is within tolerance_mm (typically 3 to
// 5 measurements). While iterating it meshes only thin regions around the
// measuring planes: the lattice is fixed in the world, so those triangles are
// the full mesh's triangles there, and the measurements are the same. The full
// mesh then loses its shortest edges away from those regions
// (collapse_fraction) and is measured once more, for every measurement of its
// sex (BodyMeasurementKeys(sex): the nine targets and the others, which it
// measures without fitting them): measured_mm are those values.
//
// World frame: mm, +Z up, feet on z = 0, facing +X, left side towards +Y.
// Deterministic: the same parameters and options give the same mesh bytes at
// any thread count.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "polescan/body/body_parameters.h"
#include "polescan/body/body_parts.h"
#include "polescan/measure/body_measurements.h"
#include "polescan/mesh/triangle_mesh.h"

namespace polescan {

struct GenerateBodyOptions {
  // Edge of the marching cells, mm. Smaller is smoother and slower (time and
  // triangles grow as 1 / grid^2).
  double grid_mm = 3.5;
  // Iterate until every target is within this of its value, mm.
  double tolerance_mm = 0.5;
  // Give up (and return the closest body found) after this many measurements.
  int max_iterations = 12;
  // Edges shorter than this fraction of grid_mm are collapsed in the final mesh
  // (edge_collapse.h): marching tetrahedra's slivers go, and about 60 % of the
  // triangles with them, at a cost of hundredths of a millimetre. 0 keeps them.
  double collapse_fraction = 0.45;
  void Check() const;  // InputError naming the field
};

struct GeneratedBody {
  std::string id;
  Sex sex = Sex::kMale;
  BodyParameters parameters;
  // Closed 2-manifold, outward counter-clockwise faces; vertex_labels are BodyPart ids.
  TriangleMesh mesh;
  // Per vertex: BodyZone bits (kZoneSubmental | kZoneAxillary | kZoneGroin).
  std::vector<std::uint8_t> zones;
  // Surface landmarks: the ones the measurement definitions use, plus vertex,
  // suprasternale, submental, and the left-side mirror images (radiale_left,
  // stylion_left, knee_left, lateral_femoral_epicondyle_left, lateral_malleolus_left,
  // gluteal_furrow_left).
  Landmarks landmarks;
  std::map<std::string, double> targets_mm;   // the nine targets (TargetKeys())
  std::map<std::string, double> measured_mm;  // every key of BodyMeasurementKeys(sex), measured on `mesh`
  std::map<std::string, double> deviation_mm; // measured - target, for the targets' keys
  int iterations = 0;       // measurements made
  bool converged = false;   // every |deviation| <= tolerance
  double grid_mm = 0, tolerance_mm = 0;

  double MaxAbsDeviation() const;
  // {"format_name": "polescan-body-truth", "format_version": "1.0.0", "id",
  //  "sex", "measurements_mm", "targets_mm", "deviation_mm", "dimensions_mm",
  //  "landmarks_mm", "arm_abduction_deg", "leg_spread_deg", "fit", "mesh",
  //  "parts", "zones"}; every length in mm.
  nlohmann::json ToTruthJson() const;
};

GeneratedBody GenerateBody(const BodyParameters& parameters, const GenerateBodyOptions& options = {});

}  // namespace polescan
