#include "polescan/body/body_landmarks.h"

#include <cmath>
#include <optional>
#include <string>

#include "polescan/util/error.h"

namespace polescan {

namespace {

constexpr double kNotFound = 1e6;  // the height of a crotch probe that hit nothing, mm

// The inframammary fold below `bust_point`: on the front profile of the body
// in the sagittal plane through the bust point, between it and the tenth-rib
// level, the point deepest behind the chord joining the profile's two ends
// (where a ruler laid from the bust point down to the ribs bridges the
// crease), by 4 mm steps refined to 0.5 mm.
Eigen::Vector3d InframammaryFold(const BodyShape& shape, const Eigen::Vector3d& bust_point, double z_rib,
                                 const std::string& name) {
  auto front_at = [&](double z) {
    const auto hit = shape.CastRay({0, bust_point.y(), z}, Eigen::Vector3d::UnitX(), 400);
    if (!hit) throw InternalError("body generator: landmark " + name + ": no front surface at z = " + std::to_string(z));
    return *hit;
  };
  const Eigen::Vector3d rib = front_at(z_rib);
  // How far the profile at z lies behind the chord, horizontally.
  auto depth = [&](const Eigen::Vector3d& p) {
    const double t = (bust_point.z() - p.z()) / (bust_point.z() - rib.z());
    return bust_point.x() + t * (rib.x() - bust_point.x()) - p.x();
  };
  Eigen::Vector3d best = rib;
  auto consider = [&](double z) {
    const Eigen::Vector3d p = front_at(z);
    if (depth(p) > depth(best)) best = p;
  };
  for (double z = bust_point.z() - 4; z > z_rib; z -= 4) consider(z);
  const double z_best = best.z();
  for (double z = z_best - 3.5; z <= z_best + 3.5; z += 0.5) {
    if (z < bust_point.z() && z > z_rib) consider(z);
  }
  return best;
}

}  // namespace

Landmarks FindBodyLandmarks(const BodyShape& shape) {
  const BodyAnatomy& anatomy = shape.anatomy();
  const ShapeControls& controls = shape.controls();
  Landmarks out;
  auto put = [&](const std::string& name, const Eigen::Vector3d& start, const Eigen::Vector3d& direction,
                 double max_distance = 400) {
    const auto hit = shape.CastRay(start, direction.normalized(), max_distance);
    if (!hit) throw InternalError("body generator: landmark " + name + " not found on the surface");
    out[name] = *hit;
    return *hit;
  };
  const double top = controls.head_top_z;
  put("vertex", {anatomy.head_centre_x, 0, top + 50}, -Eigen::Vector3d::UnitZ());
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX();
  for (int side : {+1, -1}) {
    const std::string suffix = side > 0 ? "_left" : "_right";
    put("acromion" + suffix, {anatomy.shoulder_joint_left.x(), side * controls.acromion_half_breadth, top},
        -Eigen::Vector3d::UnitZ(), 1000);
    const Eigen::Vector3d d = anatomy.arm_direction_left;
    const Eigen::Vector3d lateral(0, d.z() * -1, d.y());  // perpendicular to the arm, outwards and up
    put("radiale" + suffix, MirrorToSide(anatomy.elbow_left + 0.02 * (anatomy.wrist_left - anatomy.elbow_left), side),
        MirrorToSide(lateral, side));
    put("stylion" + suffix, MirrorToSide(anatomy.wrist_left, side), x);
    const Eigen::Vector3d chest_point = put("chest_point" + suffix, {0, side * anatomy.chest_point_y, anatomy.z_chest}, x);
    if (anatomy.bust) {
      out["inframammary_fold" + suffix] =
          InframammaryFold(shape, chest_point, anatomy.z_rib, "inframammary_fold" + suffix);
    }
    // The armpit's apex: the highest point of the gap between the arm and the
    // side of the trunk, where rays cast up from below it stop highest (where
    // the arm touches the trunk, the top of the gap is the bottom of the contact).
    {
      const double x0 = anatomy.shoulder_joint_left.x(), z0 = anatomy.z_chest - 250;
      std::optional<Eigen::Vector3d> apex;
      auto probe = [&](double y) {
        const Eigen::Vector3d start(x0, side * y, z0);
        if (shape.Evaluate(start) < 0) return;  // inside the trunk or the arm
        const auto hit = shape.CastRay(start, Eigen::Vector3d::UnitZ(), 800);
        if (hit && hit->z() < anatomy.shoulder_joint_left.z() && (!apex || hit->z() > apex->z())) apex = *hit;
      };
      for (double y = anatomy.trunk_half_width_at_axilla - 40; y <= anatomy.shoulder_joint_left.y() + 20; y += 3)
        probe(y);
      if (apex) {
        const double y_best = std::abs(apex->y());
        for (double y = y_best - 3; y <= y_best + 3; y += 0.5) probe(y);
      } else {
        // No gap under the shoulder at all: along the bisector of arm and trunk side.
        const double half = 0.5 * anatomy.arm_angle;
        apex = shape.CastRay(MirrorToSide(anatomy.shoulder_joint_left, side),
                             {0, side * std::sin(half), -std::cos(half)}, 400);
      }
      if (!apex) throw InternalError("body generator: landmark axilla" + suffix + " not found on the surface");
      out["axilla" + suffix] = *apex;
    }
    put("knee" + suffix, MirrorToSide(anatomy.knee_left, side), x);
    put("lateral_femoral_epicondyle" + suffix, MirrorToSide(anatomy.knee_left, side),
        MirrorToSide(Eigen::Vector3d::UnitY(), side));
    put("lateral_malleolus" + suffix, MirrorToSide(anatomy.ankle_left, side),
        MirrorToSide(Eigen::Vector3d::UnitY(), side));
  }
  put("omphalion", {0, 0, anatomy.z_waist}, x);
  put("buttock_point", {0, anatomy.buttock_point_y, anatomy.z_buttock}, -x);
  put("neck_front", anatomy.neck_tape_centre, Eigen::Vector3d(anatomy.neck_axis.z(), 0, -anatomy.neck_axis.x()));
  put("neck_back", anatomy.neck_tape_centre, Eigen::Vector3d(-anatomy.neck_axis.z(), 0, anatomy.neck_axis.x()));
  const double neck_x_at = anatomy.neck_tape_centre.x() - (anatomy.neck_tape_centre.z() - anatomy.z_cervicale) *
                                                              anatomy.neck_axis.x() / anatomy.neck_axis.z();
  put("cervicale", {neck_x_at, 0, anatomy.z_cervicale}, -x);
  put("suprasternale", {neck_x_at, 0, anatomy.z_suprasternale}, x);
  put("submental", anatomy.lower_face_centre, {0.35, 0, -1});

  // Crotch: the lowest point of the trunk's underside between the legs (where an
  // anthropometer pushed up between the thighs stops), by a search along x.
  auto crotch_at = [&](double cx) {
    const auto hit = shape.CastRay({cx, 0, 1}, Eigen::Vector3d::UnitZ(), 2000);
    return hit ? *hit : Eigen::Vector3d(cx, 0, kNotFound);
  };
  Eigen::Vector3d crotch = crotch_at(anatomy.trunk_bottom_centre_x);
  for (double cx = anatomy.trunk_bottom_centre_x - 60; cx <= anatomy.trunk_bottom_centre_x + 60; cx += 6) {
    const Eigen::Vector3d c = crotch_at(cx);
    if (c.z() < crotch.z()) crotch = c;
  }
  for (double cx = crotch.x() - 5; cx <= crotch.x() + 5; cx += 1) {
    const Eigen::Vector3d c = crotch_at(cx);
    if (c.z() < crotch.z()) crotch = c;
  }
  if (crotch.z() >= kNotFound) throw InternalError("body generator: no crotch between the legs");
  out[kLandmarkCrotch] = crotch;
  // Gluteal furrow: the back of the right thigh, furrow_drop below the crotch.
  const double z_furrow = crotch.z() - anatomy.furrow_drop;
  const Eigen::Vector3d hip = MirrorToSide(anatomy.hip_joint_left, -1),
                        leg = MirrorToSide(anatomy.leg_direction_left, -1);
  const Eigen::Vector3d on_axis = hip + (hip.z() - z_furrow) / -leg.z() * leg;
  put(kLandmarkGlutealFurrowRight, on_axis, -x);
  {
    const Eigen::Vector3d left_axis = anatomy.hip_joint_left + (anatomy.hip_joint_left.z() - z_furrow) /
                                                                   -anatomy.leg_direction_left.z() *
                                                                   anatomy.leg_direction_left;
    put("gluteal_furrow_left", left_axis, -x);
  }
  return out;
}

}  // namespace polescan
