// The landmarks of a fitted template (fit_model.h), found on its final
// surface:
//
//   const Landmarks l = FitLandmarks(body_template, shaped, fitted, turn, centre);
//
// - Each landmark of the template where the shape-space fit put it (the fit
//   moves whole regions, so a landmark keeps its place in its region),
//   dropped onto the final surface.
// - Then those the surface defines by itself, found on it again in the
//   subject's own frame (facing +X, left +Y): the vertex (the highest point);
//   the crotch, the axillae and the submental point (measure/landmarks.h);
//   the buttock point; the bust points; and the acromia from the arm's axis
//   (ArmAxis, AcromionFromArm below).
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "polescan/fit/body_template.h"
#include "polescan/measure/body_measurements.h"
#include "polescan/mesh/triangle_mesh.h"

namespace polescan {

Landmarks FitLandmarks(const BodyTemplate& body_template, const std::vector<Eigen::Vector3d>& shaped,
                       const TriangleMesh& fitted, const Eigen::Matrix3d& turn, const Eigen::Vector3d& centre);

struct AxisLine {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction = -Eigen::Vector3d::UnitZ();  // unit, pointing down (towards the hand)
};

// The axis of a straight arm: the line through the centroids of thin slabs
// (3 % of the region's length) across its upper arm, from 35 to 85 % of that
// region's length from the shoulder, and across its forearm, from 10 to
// 80 % (the deltoid and the hand left out), by least squares. Vertices are
// the mesh's, whose even spacing makes their centroid the section's.
// Nothing when a region has fewer than 50 vertices.
std::optional<AxisLine> ArmAxis(const TriangleMesh& mesh, int upper_arm_label, int forearm_label);

// The acromion of a standing body (facing +X, the arm on the side `side`: +1
// left, -1 right) from its arm's axis: the shoulder joint lies on the axis
// 40 mm below the acromion (polescan's body generator puts the humeral head
// there), and the acromion 14 mm further out than the joint's point of the
// axis. The 14 mm are measured, not derived: on a calibration set of 12
// generated subjects (seed 7, through the paper's rig), acromia placed 21 mm
// out (the generator's 12 mm plus the 9 mm by which the slab-centroid axis
// runs inside its true joint) lay 6.7 mm too far out (SD 5.6, n = 24). Its
// height is the top of the surface there (the highest face above it), found
// by a few rounds from `start` (a first guess, such as the template's).
std::optional<Eigen::Vector3d> AcromionFromArm(const TriangleMesh& mesh, const AxisLine& axis, int side,
                                               const Eigen::Vector3d& start);

struct NeckTape {
  Eigen::Vector3d front, back;  // the tape plane's midline points (neck_front, neck_back)
  double tilt_deg = 0;          // the neck axis's lean forwards from the vertical
};

// The neck girth's tape on a standing body (facing +X), as polescan's body
// generator lays it: perpendicular to the neck's axis, passing 14.5 mm above
// the cervicale behind (the generator's rule: 13.6 mm mean, 2.1 SD, over 20
// subjects, its neck_back where the window it keeps the tape in does not
// clamp it) and under the chin in front. The axis leans forwards by
// atan(rise / depth), within 12-30 degrees, where rise is the cervicale's
// height over the submental point plus 42 mm (the generator's menton lies
// about 12 mm below the submental point) and depth the neck's depth.
// Nothing when the midline section has no back at that height or no front.
std::optional<NeckTape> FindNeckTape(const TriangleMesh& mesh, const Eigen::Vector3d& cervicale,
                                     const Eigen::Vector3d& submental, double neck_depth_mm);

}  // namespace polescan
