#include "polescan/body/body_shape.h"

#include <algorithm>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "polescan/util/error.h"

namespace polescan {
namespace {

using body_shapes::Ellipsoid;
using body_shapes::EllipsePerimeter;
using body_shapes::LoftLevel;
using body_shapes::SegmentKnot;
using body_shapes::SmoothMin;
using body_shapes::SuperellipsePerimeter;
using body_shapes::TaperedSegment;

constexpr double kFar = 1e6;  // the value of a primitive where it cannot matter
constexpr double kDegToRad = M_PI / 180.0;

double Lerp(double a, double b, double t) { return a + t * (b - a); }

// A trunk cross-section: half-width a along y, front and back depths from the
// centre line, superellipse exponent n.
struct Section {
  double a, front, back, n;
  Section Scaled(double s) const { return {a * s, front * s, back * s, n}; }
};

double SectionPerimeter(double a, double front, double back, double n) {
  // The front half is half the superellipse with depth `front`, the back half
  // half the one with depth `back`.
  return 0.5 * (SuperellipsePerimeter(a, front, n) + SuperellipsePerimeter(a, back, n));
}

// A section with the measured breadth (2 a) and depth (front + back) whose
// perimeter is `girth`: by its exponent within [n_lo, n_hi]; past those, by
// scaling (all of it when the girth is small; mostly the width when it is large,
// since tapes pass over muscle that calipers squeeze).
Section FitSection(double a, double front, double back, double girth, double n_lo, double n_hi) {
  const double p_lo = SectionPerimeter(a, front, back, n_lo);
  if (p_lo >= girth) return Section{a, front, back, n_lo}.Scaled(girth / p_lo);
  const double p_hi = SectionPerimeter(a, front, back, n_hi);
  if (p_hi <= girth) {
    double lo = 1, hi = 2;
    for (int i = 0; i < 30; ++i) {
      const double w = 0.5 * (lo + hi);
      const double d = std::sqrt(w);
      (SectionPerimeter(a * w, front * d, back * d, n_hi) < girth ? lo : hi) = w;
    }
    const double w = 0.5 * (lo + hi), d = std::sqrt(w);
    return {a * w, front * d, back * d, n_hi};
  }
  double lo = n_lo, hi = n_hi;
  for (int i = 0; i < 40; ++i) {
    const double n = 0.5 * (lo + hi);
    (SectionPerimeter(a, front, back, n) < girth ? lo : hi) = n;
  }
  return {a, front, back, 0.5 * (lo + hi)};
}

std::vector<SegmentKnot> Mirrored(std::vector<SegmentKnot> knots, int side) {
  // The right side's e2 is minus the mirror image of the left side's (a
  // reflection reverses cross products), so its o2 offsets change sign.
  for (SegmentKnot& k : knots) k.o2 *= side;
  return knots;
}

}  // namespace

// ---- construction ----

int BodyShape::AddSegment(const TaperedSegment& segment, BodyPart part, double margin) {
  segments_.push_back(segment);
  Eigen::AlignedBox3d box = segment.Bounds();
  bounds_.extend(box);
  box.min().array() -= margin;
  box.max().array() += margin;
  primitives_.push_back({Kind::kSegment, int(segments_.size()) - 1, part, box});
  return int(primitives_.size()) - 1;
}

int BodyShape::AddEllipsoid(const Ellipsoid& ellipsoid, BodyPart part, double margin) {
  ellipsoids_.push_back(ellipsoid);
  Eigen::AlignedBox3d box = ellipsoid.Bounds();
  bounds_.extend(box);
  box.min().array() -= margin;
  box.max().array() += margin;
  primitives_.push_back({Kind::kEllipsoid, int(ellipsoids_.size()) - 1, part, box});
  return int(primitives_.size()) - 1;
}

int BodyShape::AddChain(const std::vector<int>& members, const std::vector<double>& blends) {
  Chain chain{members, blends, Eigen::AlignedBox3d()};
  chain.box.setEmpty();
  for (int m : members) chain.box.extend(primitives_[std::size_t(m)].box);
  chains_.push_back(chain);
  return int(chains_.size()) - 1;
}

void BodyShape::AddStep(int chain, int mirror, double pair_blend, double join_blend) {
  steps_.push_back({chain, mirror, pair_blend, join_blend});
}

// Beyond its own bounds plus this margin a primitive's field (close to a
// distance) exceeds the widest seam (50 mm) by far, so leaving it out there
// changes nothing near the surface.
constexpr double kMargin = 100;

BodyShape::BodyShape(const BodyParameters& parameters, const ShapeControls& controls)
    : parameters_(parameters), controls_(controls) {
  bounds_.setEmpty();
  anatomy_.arm_angle = parameters.arm_abduction_deg * kDegToRad;
  anatomy_.leg_angle = parameters.leg_spread_deg * kDegToRad;
  const double stature = controls.head_top_z;
  // Landmark levels, kept in anatomical order even for unusual combinations.
  const double z_crotch = controls.crotch_z;
  anatomy_.z_buttock = std::max(Dimension(Driver::kButtockHeight), z_crotch + 25);
  anatomy_.z_waist = std::max(Dimension(Driver::kWaistHeight), anatomy_.z_buttock + 60);
  anatomy_.z_rib = std::max(Dimension(Driver::kTenthRibHeight), anatomy_.z_waist + 25);
  anatomy_.z_chest = std::max(Dimension(Driver::kChestHeight), anatomy_.z_rib + 50);
  anatomy_.z_axilla = std::max(Dimension(Driver::kAxillaHeight), anatomy_.z_chest + 25);
  anatomy_.z_suprasternale = std::max(Dimension(Driver::kSuprasternaleHeight), anatomy_.z_axilla + 40);
  anatomy_.z_cervicale = std::max(
      {Dimension(Driver::kCervicaleHeight), anatomy_.z_suprasternale + 40, Dimension(Driver::kAcromionHeight) + 30});
  anatomy_.z_tragion = stature - Dimension(Driver::kTragionTopOfHead);
  anatomy_.z_menton = std::min(anatomy_.z_tragion + 20 - Dimension(Driver::kMentonSellionLength), stature - 190);
  // The thigh is measured this far below the crotch, where the thighs stand
  // clear of each other and of the seam with the trunk.
  anatomy_.furrow_drop = 0.015 * stature;
  SetUpNeck();
  SetUpLegs();
  BuildTrunk();
  BuildHeadAndNeck();
  BuildArm(+1);
  BuildArm(-1);
  BuildLeg(+1);
  BuildLeg(-1);
  bounds_.min().array() -= 10;
  bounds_.max().array() += 10;
}

ShapeControls BodyShape::InitialControls(const BodyParameters& p) {
  ShapeControls c;
  c.head_top_z = p.at(kStature);
  // The seams between trunk and thighs sag below the trunk's bottom.
  c.crotch_z = p.at(kCrotchHeight) + 6;
  c.acromion_half_breadth = 0.5 * p.at(kShoulderBreadth);
  return c;
}

void BodyShape::BuildTrunk() {
  const bool female = parameters_.sex == Sex::kFemale;
  const ShapeControls& c = controls_;
  const double z_crotch = c.crotch_z;

  // Sections at the three girth levels, from ANSUR breadths and depths. The
  // hips are at least as wide as the thighs below them, so that the outline of
  // the hip runs on down the thigh instead of stepping out to it.
  const Section hip = FitSection(std::max(0.5 * Dimension(Driver::kHipBreadth), anatomy_.thigh_outer_at_furrow + 4),
                                 0.42 * Dimension(Driver::kButtockDepth), 0.58 * Dimension(Driver::kButtockDepth),
                                 0.97 * Target(kHipGirth), 2.0, 2.8)
                          .Scaled(c.hip_scale);
  const Section waist = FitSection(0.5 * Dimension(Driver::kWaistBreadth), 0.55 * Dimension(Driver::kWaistDepth),
                                   0.45 * Dimension(Driver::kWaistDepth), Target(kWaistGirth), 2.0, 2.7)
                            .Scaled(c.waist_scale);
  // Women: the trunk under the bust; the breasts below make up the rest.
  const double chest_depth = Dimension(Driver::kChestDepth);
  const Section chest = female ? FitSection(0.48 * Dimension(Driver::kChestBreadth), 0.40 * chest_depth,
                                            0.40 * chest_depth, 0.86 * Target(kChestGirth), 2.0, 2.6)
                                     .Scaled(c.chest_scale)
                               : FitSection(0.5 * Dimension(Driver::kChestBreadth), 0.5 * chest_depth,
                                            0.5 * chest_depth, Target(kChestGirth), 2.0, 2.7)
                                     .Scaled(c.chest_scale);

  const double y_shoulder = c.acromion_half_breadth - 12;
  const double x_shoulder = -0.04 * chest_depth;
  anatomy_.trunk_bottom_centre_x = 0;

  const double neck_side = anatomy_.neck_side, neck_depth = anatomy_.neck_depth;
  auto neck_axis_x = [&](double z) {
    return anatomy_.neck_top.x() - (anatomy_.neck_top.z() - z) * anatomy_.neck_axis.x() / anatomy_.neck_axis.z();
  };

  std::vector<LoftLevel> levels;
  auto add = [&](double z, const Section& s, double centre_x) {
    if (!levels.empty() && z <= levels.back().z + 1) z = levels.back().z + 1;
    levels.push_back({z, s.a, s.front, s.back, centre_x, s.n});
  };
  // Below the hips the trunk narrows to the strip between the thighs, so the
  // inner thighs rise into an arch instead of meeting a flat underside, and
  // the thighs' outsides carry the outline of the hips on down.
  const Section bottom{hip.a * 0.36, hip.front * 0.74, hip.back * 0.78, 2.2};
  add(z_crotch, bottom, 0);
  add(z_crotch + 0.55 * (anatomy_.z_buttock - z_crotch), {hip.a * 0.97, hip.front * 0.92, hip.back * 0.95, hip.n}, 0);
  add(anatomy_.z_buttock, hip, 0);
  anatomy_.hip_half_width = hip.a;
  const double w_upper_hip = female ? 0.35 : 0.45;
  add(anatomy_.z_buttock + 0.45 * (anatomy_.z_waist - anatomy_.z_buttock),
      {Lerp(hip.a, waist.a, w_upper_hip), Lerp(hip.front, waist.front, 0.5), Lerp(hip.back, waist.back, 0.6),
       Lerp(hip.n, waist.n, 0.5)},
      0);
  add(anatomy_.z_waist, waist, (female ? 0.05 : 0.03) * Dimension(Driver::kWaistDepth));
  const double w_rib = female ? 0.30 : 0.45;
  add(anatomy_.z_rib,
      {Lerp(waist.a, chest.a, w_rib), Lerp(waist.front, chest.front, 0.5), Lerp(waist.back, chest.back, 0.55),
       Lerp(waist.n, chest.n, 0.5)},
      0.01 * Dimension(Driver::kWaistDepth));
  add(anatomy_.z_chest, chest, 0);
  // The latissimus makes the trunk widest just under the armpits.
  add(anatomy_.z_axilla, {(female ? 1.0 : 1.03) * chest.a, chest.front * 0.95, chest.back * 1.0, chest.n}, -5);
  anatomy_.trunk_half_width_at_axilla = (female ? 1.0 : 1.03) * chest.a;
  // Above the armpits the thorax narrows and its front curves back to the
  // sternal notch; trapezius and deltoids (below) make the shoulders.
  const double z_shoulder = std::min(Dimension(Driver::kAcromionHeight), anatomy_.z_suprasternale) - 25;
  add(z_shoulder, {0.86 * chest.a, chest.front * 0.78, chest.back * 0.93, 2.3}, x_shoulder - 3);
  {
    const double z = anatomy_.z_suprasternale + 5;
    add(z, {0.62 * chest.a, chest.front * 0.60, chest.back * 0.80, 2.2}, x_shoulder - 5);
  }
  // The top of the trunk stays under the cervicale, so that the back of the
  // neck is free above it; the neck and the trapezius blend it in.
  {
    const double z = anatomy_.z_cervicale - 22;
    const double cx = neck_axis_x(z);
    add(z, {1.25 * neck_side, 0.9 * neck_depth, 1.12 * neck_depth, 2.1}, cx);
  }
  {
    const double z = anatomy_.z_cervicale - 4;
    const double cx = neck_axis_x(z);
    add(z, {1.0 * neck_side, 0.5 * neck_depth, 0.95 * neck_depth, 2.0}, cx);
  }
  loft_ = body_shapes::Loft(levels, 0.8 * bottom.a, 30, 12);
  primitives_.push_back({Kind::kLoft, 0, kPartTorso, loft_.Bounds()});
  {
    Eigen::AlignedBox3d& box = primitives_.back().box;
    bounds_.extend(box);
    box.min().array() -= kMargin;
    box.max().array() += kMargin;
  }
  AddStep(AddChain({0}, {0}), -1, 0, 0);

  // Buttocks: two ellipsoids behind the hip section give the cleft and, at
  // their lower edge, the gluteal fold.
  {
    const double hb = Dimension(Driver::kHipBreadth) * c.hip_scale;
    const double rz = std::clamp(0.75 * (anatomy_.z_buttock - z_crotch) + 25, 45.0, 85.0);
    const double ry = 0.25 * hb, rx = 0.55 * ry;
    anatomy_.buttock_point_y = -0.2 * hb;
    const Eigen::Vector3d centre(-hip.back + rx - 6, 0.2 * hb, anatomy_.z_buttock - 0.2 * rz);
    const int left = AddEllipsoid(Ellipsoid(centre, {rx, ry, rz}), kPartTorso, kMargin);
    const int right = AddEllipsoid(Ellipsoid(MirrorToSide(centre, -1), {rx, ry, rz}), kPartTorso, kMargin);
    AddStep(AddChain({left}, {0}), AddChain({right}, {0}), 10, 45);
  }
  // Bust (women): two teardrops on the chest reaching the measured chest depth.
  if (female) {
    const double s = c.chest_scale;
    const double breadth = Dimension(Driver::kChestBreadth) * s;
    const double r = 0.26 * breadth;
    const double bust_x = chest_depth * s - chest.back;
    anatomy_.chest_point_y = 0.34 * breadth;
    anatomy_.bust = true;
    // A teardrop: from high on the chest wall, inside it, down and forwards to
    // a round lower pole whose front is the bust point.
    const Eigen::Vector3d top(chest.front * 0.50, 0.85 * anatomy_.chest_point_y, anatomy_.z_chest + 1.0 * r);
    const Eigen::Vector3d pole(bust_x - 0.62 * r, 1.04 * anatomy_.chest_point_y, anatomy_.z_chest - 0.05 * r);
    // r1 across (e1 ~ y), r2 front-back.
    const std::vector<SegmentKnot> knots = {{0, 0.45 * r, 0.20 * r}, {0.6, 0.88 * r, 0.50 * r}, {1, 1.0 * r, 0.62 * r}};
    const int left = AddSegment(TaperedSegment(top, pole, Eigen::Vector3d::UnitY(), knots), kPartTorso, kMargin);
    const int right = AddSegment(
        TaperedSegment(MirrorToSide(top, -1), MirrorToSide(pole, -1), -Eigen::Vector3d::UnitY(), Mirrored(knots, -1)),
        kPartTorso, kMargin);
    AddStep(AddChain({left}, {0}), AddChain({right}, {0}), 15, 40);
  } else {
    anatomy_.chest_point_y = 0.33 * Dimension(Driver::kChestBreadth) * c.chest_scale;
  }
  // Trapezius: from the side of the neck down and out to the acromion; its top
  // is the shoulder line.
  {
    const double z_acromion = Dimension(Driver::kAcromionHeight);
    // It starts low on the side of the neck, so the neck's tape plane clears it.
    const Eigen::Vector3d from(neck_axis_x(anatomy_.z_cervicale) - 10, 0.55 * neck_side, anatomy_.z_cervicale - 45);
    const Eigen::Vector3d to(x_shoulder - 5, y_shoulder - 22, z_acromion - 24);
    const std::vector<SegmentKnot> knots = {{0, 48, 32}, {0.5, 50, 30}, {1, 46, 28}};
    int ids[2];
    for (int side : {+1, -1}) {
      ids[side > 0 ? 0 : 1] = AddSegment(TaperedSegment(MirrorToSide(from, side), MirrorToSide(to, side),
                                                        Eigen::Vector3d::UnitX(), Mirrored(knots, side)),
                                         kPartTorso, kMargin);
    }
    AddStep(AddChain({ids[0]}, {0}), AddChain({ids[1]}, {0}), 0, 30);
  }
}

void BodyShape::SetUpNeck() {
  // The neck leans forwards. The tape plane, perpendicular to its axis, must
  // pass under the chin in front and above the top of the trunk (the
  // cervicale) behind: over the neck's depth it rises 2 b tan(tilt), so the
  // lean grows with the height the cervicale has over the chin.
  const double neck_girth = Target(kNeckGirth) * controls_.neck_scale;
  anatomy_.neck_side = neck_girth / EllipsePerimeter(1.0, 0.92);
  anatomy_.neck_depth = 0.92 * anatomy_.neck_side;
  // The lean and the tape's place follow the target, not the fitting control,
  // so that fitting the girth does not move the plane it is measured in.
  const double b = 0.92 * Target(kNeckGirth) / EllipsePerimeter(1.0, 0.92);
  const double rise = (anatomy_.z_cervicale + 15) - (anatomy_.z_menton - 15) + 6;
  const double tilt = std::clamp(std::atan2(rise, 2 * b), 12 * kDegToRad, 30 * kDegToRad);
  anatomy_.neck_axis = Eigen::Vector3d(std::sin(tilt), 0, std::cos(tilt));
  anatomy_.head_length = Dimension(Driver::kHeadLength);
  anatomy_.head_centre_x = -0.04 * Dimension(Driver::kChestDepth) + 14;
  anatomy_.neck_top = Eigen::Vector3d(anatomy_.head_centre_x - 0.13 * anatomy_.head_length, 0, anatomy_.z_menton + 8);
  // Just below the laryngeal prominence, about half way up the front of the
  // neck, within that window.
  const double lo = std::max(anatomy_.z_suprasternale + 25, anatomy_.z_cervicale + 15 - 2 * b * std::tan(tilt));
  const double hi = anatomy_.z_menton - 15;
  const double tape_front_z =
      lo <= hi ? std::clamp(anatomy_.z_suprasternale + 0.55 * (anatomy_.z_menton - anatomy_.z_suprasternale), lo, hi)
               : hi;
  const double tape_axis_z = tape_front_z + b * std::sin(tilt);
  anatomy_.neck_tape_centre =
      anatomy_.neck_top - (anatomy_.neck_top.z() - tape_axis_z) / std::cos(tilt) * anatomy_.neck_axis;
}

void BodyShape::BuildHeadAndNeck() {
  const ShapeControls& c = controls_;
  const double stature = c.head_top_z;
  const double neck_side = anatomy_.neck_side, neck_depth = anatomy_.neck_depth;
  const double L = anatomy_.head_length, B = Dimension(Driver::kHeadBreadth);
  const Eigen::Vector3d neck_top = anatomy_.neck_top;
  const double tilt = std::atan2(anatomy_.neck_axis.x(), anatomy_.neck_axis.z());
  const Eigen::Vector3d front(std::cos(tilt), 0, -std::sin(tilt));  // perpendicular to the axis, forwards
  const double bottom_z = anatomy_.z_suprasternale - 25;
  const Eigen::Vector3d neck_bottom = neck_top - (neck_top.z() - bottom_z) / std::cos(tilt) * anatomy_.neck_axis;
  const double length = (neck_top - neck_bottom).norm();
  const double t_tape = (anatomy_.neck_tape_centre - neck_bottom).norm() / length;
  // Flared at its base (inside the trunk), even around the tape, slimmer under the head.
  std::vector<SegmentKnot> knots;
  for (const SegmentKnot& k : std::vector<SegmentKnot>{{0, 1.12 * neck_depth, 1.15 * neck_side},
                                                       {t_tape - 0.30, 1.05 * neck_depth, 1.05 * neck_side},
                                                       {t_tape - 0.10, neck_depth, neck_side},
                                                       {t_tape + 0.10, neck_depth, neck_side},
                                                       {t_tape + 0.30, 0.97 * neck_depth, 0.98 * neck_side},
                                                       {1, 0.95 * neck_depth, 0.97 * neck_side}}) {
    // Keep knots in order and apart (a short neck drops the outer ones).
    if (k.t < 0 || k.t > 1 || (!knots.empty() && k.t < knots.back().t + 0.04)) continue;
    knots.push_back(k);
  }
  if (knots.back().t < 1) knots.back().t = 1;
  const int neck = AddSegment(TaperedSegment(neck_bottom, neck_top, front, knots), kPartNeck, kMargin);
  AddStep(AddChain({neck}, {0}), -1, 0, 15);

  // Head: cranium sized to the head girth, face, chin, jaw, nose, ears.
  const double girth_scale = Dimension(Driver::kHeadGirth) / EllipsePerimeter(0.5 * L, 0.5 * B);
  const double ax = 0.5 * L * girth_scale, ay = 0.5 * B * girth_scale;
  const double z_centre = anatomy_.z_tragion + 0.30 * (stature - anatomy_.z_tragion);
  const double x0 = anatomy_.head_centre_x;
  std::vector<int> members;
  std::vector<double> blends;
  auto member = [&](int id, double blend) {
    members.push_back(id);
    blends.push_back(blend);
  };
  member(AddEllipsoid(Ellipsoid({x0, 0, z_centre}, {ax, ay, stature - z_centre}), kPartHead, kMargin), 0);
  const double z_sellion = anatomy_.z_tragion + 20;
  const double face_height = z_sellion - anatomy_.z_menton;
  // The face: one vertical tapered solid from the brow to the chin, wide at the
  // cheekbones (bizygomatic breadth ~ 0.92 head breadth), narrowing over the
  // jaw (bigonial ~ 0.75) to a round chin, its front set forwards (r1 front-back
  // with o1 its centre's forward offset, r2 across).
  {
    const double chin_round = 0.09 * L;
    // Leaning forwards a little, so the jaw line rises from the chin to the ear.
    const Eigen::Vector3d from(x0 - 0.04 * L, 0, z_sellion + 0.12 * face_height);
    const Eigen::Vector3d to(x0 + 0.10 * L, 0, anatomy_.z_menton + chin_round);
    anatomy_.lower_face_centre = Eigen::Vector3d(x0 + 0.22 * L, 0, anatomy_.z_menton + 0.30 * face_height);
    member(AddSegment(TaperedSegment(from, to, Eigen::Vector3d::UnitX(),
                                     {{0, 0.31 * L, 0.45 * B, 0.21 * L},
                                      {0.35, 0.31 * L, 0.46 * B, 0.17 * L},
                                      {0.68, 0.26 * L, 0.38 * B, 0.15 * L},
                                      {1, 0.18 * L, 0.21 * B, 0.16 * L}},
                                     1.0, chin_round / (0.18 * L)),
                      kPartHead, kMargin),
           26);
  }
  member(AddSegment(
             TaperedSegment({x0 + 0.49 * L, 0, z_sellion - 2}, {x0 + 0.49 * L + 14, 0, z_sellion - 0.40 * face_height},
                            Eigen::Vector3d::UnitY(), {{0, 5, 5}, {0.75, 10, 8}, {1, 10, 7}}),
             kPartHead, kMargin),
         7);
  for (int side : {+1, -1}) {
    const Eigen::Matrix3d tip = Eigen::AngleAxisd(-15 * kDegToRad, Eigen::Vector3d::UnitY()).toRotationMatrix();
    member(
        AddEllipsoid(Ellipsoid(MirrorToSide({x0 - 0.06 * L, ay - 6, anatomy_.z_tragion + 8}, side), {13, 8, 29}, tip),
                     kPartHead, kMargin),
        6);
  }
  AddStep(AddChain(members, blends), -1, 0, 14);
}

void BodyShape::BuildArm(int side) {
  const ShapeControls& c = controls_;
  const double s = std::sin(anatomy_.arm_angle), co = std::cos(anatomy_.arm_angle);
  const Eigen::Vector3d d(0, s, -co);  // left arm, shoulder to wrist
  const double y_joint = c.acromion_half_breadth - 12;
  const double deltoid = std::clamp(0.5 * Dimension(Driver::kBideltoidBreadth) - y_joint, 40.0, 68.0);
  // The humeral head sits about 40 mm under the acromion; the deltoid caps it
  // (its top cap is flattened to about level with the acromion).
  const Eigen::Vector3d shoulder(-0.04 * Dimension(Driver::kChestDepth), y_joint,
                                 Dimension(Driver::kAcromionHeight) - 40);
  const double upper = c.arm_scale * Dimension(Driver::kUpperArmLength),
               fore = c.arm_scale * Dimension(Driver::kForearmLength);
  const Eigen::Vector3d elbow = shoulder + upper * d, wrist = elbow + fore * d;
  if (side > 0) {
    anatomy_.shoulder_joint_left = shoulder;
    anatomy_.elbow_left = elbow;
    anatomy_.wrist_left = wrist;
    anatomy_.arm_direction_left = d;
  }
  const double biceps = 0.90 * Dimension(Driver::kBicepsGirthFlexed) / (2 * M_PI);  // relaxed
  const double forearm = 0.93 * Dimension(Driver::kForearmGirthFlexed) / (2 * M_PI);
  const double elbow_r = 0.88 * forearm;
  const double wrist_r = Dimension(Driver::kWristGirth) / (2 * M_PI);
  // The deltoid bulges outwards; on the inner side the arm must leave the side
  // of the trunk above the chest's measuring level, so that the armpit opens
  // there: its inner half-thickness m at the top satisfies
  //   y_joint + (z_joint - z_clear) tan a - m / cos a >= trunk half-width + gap.
  const double z_clear = std::max(anatomy_.z_axilla, anatomy_.z_chest + 30);
  const double inner = std::clamp(
      co * (y_joint - anatomy_.trunk_half_width_at_axilla - 12 + (shoulder.z() - z_clear) * s / co), 25.0, deltoid);
  const double r_top = 0.5 * (deltoid + inner), o_top = 0.5 * (deltoid - inner);
  const double inner_mid = std::min(0.92 * deltoid, std::max(inner, 0.9 * biceps));
  // r1 front-back, r2 across (in the frontal plane); e2 = d x e1 points inwards
  // and down for the left arm, so a negative o2 moves a section outwards.
  const std::vector<SegmentKnot> upper_knots = {{0, 0.95 * deltoid, r_top, 0, -o_top},
                                                {0.28, 0.9 * deltoid, 0.5 * (0.88 * deltoid + inner_mid), 0,
                                                 -0.5 * (0.88 * deltoid - inner_mid)},
                                                {0.55, 1.03 * biceps, 0.97 * biceps},
                                                {0.85, 0.86 * biceps, 0.84 * biceps},
                                                {1, 0.98 * elbow_r, 1.04 * elbow_r}};
  const std::vector<SegmentKnot> fore_knots = {{0, 0.98 * elbow_r, 1.04 * elbow_r},
                                               {0.25, 1.08 * forearm, 0.92 * forearm},
                                               {0.62, 0.9 * forearm, 0.76 * forearm},
                                               {1, 1.15 * wrist_r, 0.85 * wrist_r}};
  const double hand_length = Dimension(Driver::kHandLength), hand_breadth = Dimension(Driver::kHandBreadth);
  const double tip = 8.5;
  // Hand: r1 across the palm (along x, thumb forwards), r2 its thickness (the
  // palm faces the body); o2 curls the fingers a little towards the palm.
  const std::vector<SegmentKnot> hand_knots = {{0, 1.12 * wrist_r, 0.82 * wrist_r},
                                               {0.14, 0.40 * hand_breadth, 16},
                                               {0.50, 0.50 * hand_breadth, 15, 0, 1},
                                               {0.64, 0.48 * hand_breadth, 12.5, 0, 2.5},
                                               {0.82, 0.44 * hand_breadth, 10.5, 0, 4.5},
                                               {1, 0.28 * hand_breadth, tip, 0, 6}};
  const Eigen::Vector3d hand_end = wrist + (hand_length - 2 * tip) * d;
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX();
  const int upper_id = AddSegment(
      TaperedSegment(MirrorToSide(shoulder, side), MirrorToSide(elbow, side), x, Mirrored(upper_knots, side), 0.7, 1.0),
      side > 0 ? kPartUpperArmLeft : kPartUpperArmRight, kMargin);
  const int fore_id = AddSegment(TaperedSegment(MirrorToSide(elbow, side), MirrorToSide(wrist, side), x, fore_knots),
                                 side > 0 ? kPartForearmLeft : kPartForearmRight, kMargin);
  // The fingertips round off over twice the fingers' half-thickness.
  const int hand_id = AddSegment(
      TaperedSegment(MirrorToSide(wrist, side), MirrorToSide(hand_end, side), x, Mirrored(hand_knots, side), 1.0, 2.0),
      side > 0 ? kPartHandLeft : kPartHandRight, kMargin);
  // Thumb: from the front edge of the palm near the wrist, forwards and down.
  const Eigen::Vector3d palm_normal = d.cross(x);  // towards the body for the left hand
  const Eigen::Vector3d base = wrist + 0.12 * hand_length * d + 0.25 * hand_breadth * x + 6 * palm_normal;
  const Eigen::Vector3d direction = (0.82 * d + 0.45 * x + 0.30 * palm_normal).normalized();
  const int thumb_id =
      AddSegment(TaperedSegment(MirrorToSide(base, side), MirrorToSide(base + 0.30 * hand_length * direction, side),
                                MirrorToSide(palm_normal, side), {{0, 12, 11}, {0.6, 10.5, 9.5}, {1, 9, 8.5}}),
                 side > 0 ? kPartHandLeft : kPartHandRight, kMargin);
  const int chain = AddChain({upper_id, fore_id, hand_id, thumb_id}, {0, 22, 14, 10});
  if (side > 0) {
    AddStep(chain, -1, 0, 24);
  } else {
    // Pair the arms: the right arm's step was added as the mirror of the left.
    steps_.back().mirror = chain;
  }
}

void BodyShape::SetUpLegs() {
  const ShapeControls& c = controls_;
  const double z_crotch = c.crotch_z;
  anatomy_.z_hip = z_crotch + std::max(Dimension(Driver::kTrochanterHeight) - Target(kCrotchHeight), 30.0) - 10;
  const double thigh = Target(kThighGirth) * c.thigh_scale;
  // High on the thigh the section is deeper than wide (the thighs press together).
  anatomy_.thigh_side = thigh / EllipsePerimeter(1.0, 1.25);
  anatomy_.thigh_depth = 1.25 * anatomy_.thigh_side;
  const double z_furrow = z_crotch - anatomy_.furrow_drop;
  const double tan_leg = std::tan(anatomy_.leg_angle);
  // Hip joints a quarter of the hip breadth from the midline, or further when
  // needed for the thighs to clear each other by 10 mm at the gluteal furrow
  // (a tape must pass between them).
  anatomy_.y_hip = std::max(0.25 * Dimension(Driver::kHipBreadth) + 2,
                            anatomy_.thigh_side + 5 - (anatomy_.z_hip - z_furrow) * tan_leg);
  anatomy_.thigh_outer_at_furrow = anatomy_.y_hip + (anatomy_.z_hip - z_furrow) * tan_leg + anatomy_.thigh_side;
}

void BodyShape::BuildLeg(int side) {
  const ShapeControls& c = controls_;
  const double z_crotch = c.crotch_z;
  const double z_hip = anatomy_.z_hip;
  const double z_knee = Dimension(Driver::kKneeHeight) - 5, z_ankle = Dimension(Driver::kAnkleHeight) + 5;
  const double thigh_side = anatomy_.thigh_side, thigh_depth = anatomy_.thigh_depth;
  const double z_furrow = z_crotch - anatomy_.furrow_drop;
  const double y_hip = anatomy_.y_hip;
  const Eigen::Vector3d d(0, std::sin(anatomy_.leg_angle), -std::cos(anatomy_.leg_angle));
  const Eigen::Vector3d hip(0, y_hip, z_hip);
  const Eigen::Vector3d knee = hip + (z_hip - z_knee) / std::cos(anatomy_.leg_angle) * d;
  const Eigen::Vector3d ankle = hip + (z_hip - z_ankle) / std::cos(anatomy_.leg_angle) * d;
  if (side > 0) {
    anatomy_.hip_joint_left = hip;
    anatomy_.knee_left = knee;
    anatomy_.ankle_left = ankle;
    anatomy_.leg_direction_left = d;
  }
  const double t_furrow = std::clamp((z_hip - z_furrow) / (z_hip - z_knee), 0.05, 0.4);
  const double lower_thigh = Dimension(Driver::kLowerThighGirth) / (2 * M_PI);
  const double furrow_r = 0.5 * (thigh_side + thigh_depth);
  const double mid = 0.52 * furrow_r + 0.48 * lower_thigh;
  // r1 front-back, r2 across.
  // At the hip joint the thigh is still inside the pelvis: slimmer and set
  // back, so that at the buttock level the hips, not the thighs, are outermost.
  // On the outside, though, it already reaches the line of the hip above.
  const double outer_top = std::clamp(anatomy_.hip_half_width - y_hip - 2, 0.8 * thigh_side, 1.25 * thigh_side);
  const double inner_top = 0.75 * thigh_side;
  const std::vector<SegmentKnot> thigh_knots = {{0, 0.82 * thigh_depth, 0.5 * (outer_top + inner_top),
                                                 -0.12 * thigh_depth, -0.5 * (outer_top - inner_top)},
                                                {t_furrow, thigh_depth, thigh_side},
                                                {0.55, 1.06 * mid, 0.96 * mid},
                                                {0.88, 1.02 * lower_thigh, 0.98 * lower_thigh},
                                                {1, 0.98 * lower_thigh, 0.86 * lower_thigh}};
  const double calf = Dimension(Driver::kCalfGirth) / (2 * M_PI), ankle_r = Dimension(Driver::kAnkleGirth) / (2 * M_PI);
  // The knee is narrow across and deep; the calf bulges backwards.
  const std::vector<SegmentKnot> shank_knots = {{0, 0.98 * lower_thigh, 0.86 * lower_thigh},
                                                {0.30, 1.08 * calf, 0.92 * calf, -0.12 * calf},
                                                {0.65, 0.80 * calf, 0.74 * calf, -0.05 * calf},
                                                {0.88, 1.05 * ankle_r, 0.95 * ankle_r},
                                                {1, 1.10 * ankle_r, 1.05 * ankle_r}};
  // Foot along its axis, toes out by 7 degrees: r1 half height, r2 half width,
  // o1 height of the section's centre; cut flat by the floor.
  const double foot_length = Dimension(Driver::kFootLength), foot_breadth = Dimension(Driver::kFootBreadth),
               heel = Dimension(Driver::kHeelBreadth);
  const double toe_out = 7 * kDegToRad;
  const Eigen::Vector3d f(std::cos(toe_out), std::sin(toe_out), 0);
  const Eigen::Vector3d ankle_floor(ankle.x(), ankle.y(), 0);
  const double heel_cap = 28, toe_cap = 11;
  const Eigen::Vector3d heel_end = ankle_floor - 0.24 * foot_length * f + heel_cap * f;
  const Eigen::Vector3d toe_end = ankle_floor + 0.76 * foot_length * f - toe_cap * f;
  const std::vector<SegmentKnot> foot_knots = {{0, heel_cap, 0.48 * heel, 24},
                                               {0.22, 38, 0.54 * heel, 32},
                                               {0.45, 33, 0.45 * foot_breadth, 27},
                                               {0.70, 22, 0.50 * foot_breadth, 16},
                                               {0.88, 15, 0.47 * foot_breadth, 10},
                                               {1, toe_cap, 0.36 * foot_breadth, 7}};
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX();
  const int thigh_id = AddSegment(
      TaperedSegment(MirrorToSide(hip, side), MirrorToSide(knee, side), x, Mirrored(thigh_knots, side), 0.6, 1.0),
      side > 0 ? kPartThighLeft : kPartThighRight, kMargin);
  const int shank_id = AddSegment(TaperedSegment(MirrorToSide(knee, side), MirrorToSide(ankle, side), x, shank_knots),
                                  side > 0 ? kPartShankLeft : kPartShankRight, kMargin);
  TaperedSegment foot(MirrorToSide(heel_end, side), MirrorToSide(toe_end, side), Eigen::Vector3d::UnitZ(),
                      Mirrored(foot_knots, side));
  foot.SetFloor(0, 5);
  const int foot_id = AddSegment(foot, side > 0 ? kPartFootLeft : kPartFootRight, kMargin);
  const int chain = AddChain({thigh_id, shank_id, foot_id}, {0, 26, 20});
  if (side > 0) {
    AddStep(chain, -1, 8, 50);
  } else {
    steps_.back().mirror = chain;
  }
}

// ---- evaluation ----

double BodyShape::EvaluatePrimitive(const Primitive& primitive, const Eigen::Vector3d& p) const {
  switch (primitive.kind) {
    case Kind::kSegment: return segments_[std::size_t(primitive.index)].Evaluate(p);
    case Kind::kEllipsoid: return ellipsoids_[std::size_t(primitive.index)].Evaluate(p);
    case Kind::kLoft: return loft_.Evaluate(p);
  }
  return kFar;
}

double BodyShape::EvaluateChain(const Chain& chain, const Eigen::Vector3d& p) const {
  if (!chain.box.contains(p)) return kFar;
  double value = kFar;
  for (std::size_t m = 0; m < chain.members.size(); ++m) {
    const Primitive& primitive = primitives_[std::size_t(chain.members[m])];
    if (!primitive.box.contains(p)) continue;
    value = SmoothMin(value, EvaluatePrimitive(primitive, p), chain.blends[m]);
  }
  return value;
}

double BodyShape::Evaluate(const Eigen::Vector3d& p) const {
  double value = kFar;
  for (const Step& step : steps_) {
    double v = EvaluateChain(chains_[std::size_t(step.chain)], p);
    if (step.mirror >= 0) v = SmoothMin(v, EvaluateChain(chains_[std::size_t(step.mirror)], p), step.pair_blend);
    value = SmoothMin(value, v, step.join_blend);
  }
  return value;
}

void BodyShape::EvaluateMany(const std::vector<Eigen::Vector3d>& points, std::vector<double>* values) const {
  values->resize(points.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, points.size(), 2048),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      for (std::size_t i = range.begin(); i != range.end(); ++i) (*values)[i] = Evaluate(points[i]);
                    });
}

BodyPart BodyShape::PartAt(const Eigen::Vector3d& p) const {
  double best = kFar;
  BodyPart part = kPartTorso;
  for (const Primitive& primitive : primitives_) {
    if (!primitive.box.contains(p)) continue;
    const double v = EvaluatePrimitive(primitive, p);
    if (v < best) {
      best = v;
      part = primitive.part;
    }
  }
  return part;
}

std::optional<Eigen::Vector3d> BodyShape::CastRay(const Eigen::Vector3d& start, const Eigen::Vector3d& direction,
                                                  double max_distance) const {
  const bool inside = Evaluate(start) < 0;
  double t0 = 0;
  for (double t = 0; t <= max_distance;) {
    const double f = Evaluate(start + t * direction);
    if ((f < 0) != inside) {
      double lo = t0, hi = t;  // side changes in (lo, hi]
      while (hi - lo > 1e-4) {
        const double m = 0.5 * (lo + hi);
        ((Evaluate(start + m * direction) < 0) == inside ? lo : hi) = m;
      }
      return start + hi * direction;
    }
    t0 = t;
    // The field changes at most about twice as fast as the distance; far from
    // every part it is a placeholder, hence the cap.
    t += std::clamp(0.5 * std::abs(f), 0.25, 10.0);
  }
  return std::nullopt;
}

std::vector<Eigen::Vector3d> BodyShape::SurfaceSeeds() const {
  std::vector<Eigen::Vector3d> seeds;
  for (const Primitive& primitive : primitives_) {
    Eigen::Vector3d inside, direction = Eigen::Vector3d::UnitX();
    switch (primitive.kind) {
      case Kind::kSegment: {
        const TaperedSegment& s = segments_[std::size_t(primitive.index)];
        const auto section = s.SectionAt(0.5);
        inside = s.PointAt(0.5) + section[2] * s.e1() + section[3] * s.e2();
        direction = s.e1();
        break;
      }
      case Kind::kEllipsoid: inside = ellipsoids_[std::size_t(primitive.index)].centre(); break;
      case Kind::kLoft: inside = Eigen::Vector3d(0, 0, 0.5 * (loft_.bottom() + loft_.top())); break;
    }
    if (const auto hit = CastRay(inside, direction, 2000)) seeds.push_back(*hit);
  }
  return seeds;
}

}  // namespace polescan
