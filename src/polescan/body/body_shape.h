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
#include "polescan/body/implicit_shapes.h"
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

  // Surface landmarks (measure/body_measurements.h names plus more), found on
  // the implicit surface by rays cast from known inner points.
  Landmarks ComputeLandmarks() const;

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
  double D(const char* key) const { return parameters_.at(key); }

  std::vector<body_shapes::TaperedSegment> segments_;
  std::vector<body_shapes::Ellipsoid> ellipsoids_;
  body_shapes::Loft loft_;
  std::vector<Primitive> primitives_;
  std::vector<Chain> chains_;
  std::vector<Step> steps_;
  Eigen::AlignedBox3d bounds_;

  // Geometry shared between the builders and the landmarks (mm, world frame).
  double arm_angle_ = 0, leg_angle_ = 0;
  double z_buttock_ = 0, z_waist_ = 0, z_rib_ = 0, z_chest_ = 0, z_axilla_ = 0, z_cervicale_ = 0;
  double z_suprasternale_ = 0, z_menton_ = 0, z_tragion_ = 0;
  double furrow_drop_ = 0;
  double chest_point_y_ = 0, buttock_point_y_ = 0;
  double trunk_bottom_centre_x_ = 0;
  double head_centre_x_ = 0, head_length_ = 0;
  Eigen::Vector3d shoulder_joint_left_, hip_joint_left_;  // mirrored for the right side
  Eigen::Vector3d elbow_left_, wrist_left_, knee_left_, ankle_left_;
  Eigen::Vector3d arm_direction_left_, leg_direction_left_;
  Eigen::Vector3d neck_tape_centre_, neck_axis_, neck_top_;
  double neck_side_ = 0, neck_depth_ = 0;
  double trunk_half_width_at_axilla_ = 0, hip_half_width_ = 0;
  double z_hip_ = 0, y_hip_ = 0, thigh_side_ = 0, thigh_depth_ = 0, thigh_outer_at_furrow_ = 0;
  Eigen::Vector3d lower_face_centre_ = Eigen::Vector3d::Zero();
};

}  // namespace polescan
