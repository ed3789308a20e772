// The body generator's implicit body: a smooth union of a lofted trunk,
// tapered limb segments and ellipsoids (implicit_shapes.h), built from body
// parameters plus the few controls the generator's fitting loop adjusts.
// Internal to the generator (body_generator.h is the public interface); exposed
// for its tests.
//
// The parts, all sized from ANSUR II dimensions (body_parameters.h):
//   trunk    a loft of superellipse sections at the crotch, buttock (hip
//            breadth and buttock depth, fitted to the hip girth), omphalion
//            (waist breadth and depth, fitted to the waist girth), tenth rib,
//            chest (chest breadth and depth, fitted to the chest girth; under
//            the bust for women), axilla, shoulder, suprasternale and cervicale
//            levels; buttocks (two ellipsoids), trapezius (two segments), bust
//            (two teardrop segments, women)
//   neck     a segment leaning forwards so that its tape plane passes under
//            the chin and above the cervicale
//   head     a cranium ellipsoid sized to the head girth, a face segment
//            from brow to chin, nose and ears
//   arms     deltoid-capped upper arm, forearm, a mitten hand with a thumb,
//            abducted by arm_abduction_deg in the frontal plane
//   legs     thigh, shank with calf and knee, a foot cut flat by the floor,
//            spread by leg_spread_deg
// united by SmoothMin with seams of 8 to 50 mm, left and right pairs first so
// the body stays mirror-symmetric.
//
// World frame: mm, +Z up, standing on z = 0, facing +X, left towards +Y.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "polescan/body/body_parameters.h"
#include "polescan/body/body_parts.h"
#include "polescan/body/internal/implicit_shapes.h"
#include "polescan/measure/body_measurements.h"

namespace polescan {

// What the fitting loop adjusts, one control per target measurement.
struct ShapeControls {
  double head_top_z = 0;             // top of the cranium (stature), mm
  double crotch_z = 0;               // bottom of the trunk and the hip joints follow it (crotch height), mm
  double chest_scale = 1;            // trunk section and bust at the chest level (chest girth)
  double waist_scale = 1;            // trunk section at the omphalion (waist girth)
  double hip_scale = 1;              // trunk section and buttocks at the buttock level (hip girth)
  double neck_scale = 1;             // neck section (neck girth)
  double thigh_scale = 1;            // thigh sections (thigh girth)
  double arm_scale = 1;              // upper arm and forearm lengths (arm length)
  double acromion_half_breadth = 0;  // lateral position of the acromia (shoulder breadth), mm
};

// Where the builders put the body's parts, as the landmarks (body_landmarks.h)
// find them again: mm and radians, world frame; left-side points and
// directions, mirrored (MirrorToSide) for the right side.
struct BodyAnatomy {
  double arm_angle = 0, leg_angle = 0;
  double z_buttock = 0, z_waist = 0, z_rib = 0, z_chest = 0, z_axilla = 0, z_cervicale = 0;
  double z_suprasternale = 0, z_menton = 0, z_tragion = 0;
  double furrow_drop = 0;
  double chest_point_y = 0, buttock_point_y = 0;
  bool bust = false;  // breasts on the chest (women): the inframammary folds exist
  double trunk_bottom_centre_x = 0;
  double head_centre_x = 0, head_length = 0;
  Eigen::Vector3d shoulder_joint_left, hip_joint_left;  // mirrored for the right side
  Eigen::Vector3d elbow_left, wrist_left, knee_left, ankle_left;
  Eigen::Vector3d arm_direction_left, leg_direction_left;
  Eigen::Vector3d neck_tape_centre, neck_axis, neck_top;
  double neck_side = 0, neck_depth = 0;
  double trunk_half_width_at_axilla = 0, hip_half_width = 0;
  double z_hip = 0, y_hip = 0, thigh_side = 0, thigh_depth = 0, thigh_outer_at_furrow = 0;
  Eigen::Vector3d lower_face_centre = Eigen::Vector3d::Zero();
};

// The mirror image of a left-side point or vector on the side `side` (+1 left, -1 right).
inline Eigen::Vector3d MirrorToSide(const Eigen::Vector3d& v, int side) {
  return Eigen::Vector3d(v.x(), side * v.y(), v.z());
}

class BodyShape {
 public:
  BodyShape(const BodyParameters& parameters, const ShapeControls& controls);
  // Controls that put every target near its value before any measuring.
  static ShapeControls InitialControls(const BodyParameters& parameters);

  // The field: negative inside, about the distance to the surface nearby (mm).
  double Evaluate(const Eigen::Vector3d& p) const;
  // Evaluate at many points, in parallel (bitwise the same at any thread count).
  void EvaluateMany(const std::vector<Eigen::Vector3d>& points, std::vector<double>* values) const;
  // The body part whose own field is lowest at p.
  BodyPart PartAt(const Eigen::Vector3d& p) const;
  // A box holding the whole surface.
  Eigen::AlignedBox3d Bounds() const { return bounds_; }

  // A point on the surface for every primitive: seeds from which the mesher
  // finds the whole surface.
  std::vector<Eigen::Vector3d> SurfaceSeeds() const;

  const ShapeControls& controls() const { return controls_; }
  const BodyAnatomy& anatomy() const { return anatomy_; }

  // The first point where the ray from `start` along unit `direction` changes
  // side of the surface (leaves the body when it starts inside, enters it
  // otherwise), within max_distance mm; bisected to 1e-4 mm.
  std::optional<Eigen::Vector3d> CastRay(const Eigen::Vector3d& start, const Eigen::Vector3d& direction,
                                         double max_distance) const;


 private:
  enum class Kind { kSegment, kEllipsoid, kLoft };
  struct Primitive {
    Kind kind;
    int index;  // into segments_ / ellipsoids_ (the loft is unique)
    BodyPart part;
    Eigen::AlignedBox3d box;  // where it can matter (its bounds plus blend margins)
  };
  // Primitives united one after another, each with its own seam width.
  struct Chain {
    std::vector<int> members;
    std::vector<double> blends;
    Eigen::AlignedBox3d box;
  };
  // A chain (and its mirror image) united with the body so far.
  struct Step {
    int chain;
    int mirror;          // -1: none
    double pair_blend;   // seam between the chain and its mirror
    double join_blend;   // seam with the body so far
  };

  double EvaluatePrimitive(const Primitive& primitive, const Eigen::Vector3d& p) const;
  double EvaluateChain(const Chain& chain, const Eigen::Vector3d& p) const;
  int AddSegment(const body_shapes::TaperedSegment& segment, BodyPart part, double margin);
  int AddEllipsoid(const body_shapes::Ellipsoid& ellipsoid, BodyPart part, double margin);
  int AddChain(const std::vector<int>& members, const std::vector<double>& blends);
  void AddStep(int chain, int mirror, double pair_blend, double join_blend);

  void SetUpNeck();
  void SetUpLegs();
  void BuildTrunk();
  void BuildHeadAndNeck();
  void BuildArm(int side);
  void BuildLeg(int side);

  BodyParameters parameters_;
  ShapeControls controls_;
  // A shape driver's dimension, and a target's by its measure/body_measurements.h
  // constant (kHipGirth), mm.
  double Dimension(Driver driver) const { return parameters_.at(driver); }
  double Target(const char* target_key) const { return parameters_.at(target_key); }

  std::vector<body_shapes::TaperedSegment> segments_;
  std::vector<body_shapes::Ellipsoid> ellipsoids_;
  body_shapes::Loft loft_;
  std::vector<Primitive> primitives_;
  std::vector<Chain> chains_;
  std::vector<Step> steps_;
  Eigen::AlignedBox3d bounds_;
  BodyAnatomy anatomy_;
};

}  // namespace polescan
