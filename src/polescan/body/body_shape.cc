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

// The mirror image of a left-side point or vector on the side `side` (+1 left, -1 right).
Eigen::Vector3d Side(const Eigen::Vector3d& v, int side) { return Eigen::Vector3d(v.x(), side * v.y(), v.z()); }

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
  arm_angle_ = parameters.arm_abduction_deg * kDegToRad;
  leg_angle_ = parameters.leg_spread_deg * kDegToRad;
  const double stature = controls.head_top_z;
  // Landmark levels, kept in anatomical order even for unusual combinations.
  const double z_crotch = controls.crotch_z;
  z_buttock_ = std::max(D("buttock_height"), z_crotch + 25);
  z_waist_ = std::max(D("waist_height"), z_buttock_ + 60);
  z_rib_ = std::max(D("tenth_rib_height"), z_waist_ + 25);
  z_chest_ = std::max(D("chest_height"), z_rib_ + 50);
  z_axilla_ = std::max(D("axilla_height"), z_chest_ + 25);
  z_suprasternale_ = std::max(D("suprasternale_height"), z_axilla_ + 40);
  z_cervicale_ = std::max({D("cervicale_height"), z_suprasternale_ + 40, D("acromion_height") + 30});
  z_tragion_ = stature - D("tragion_top_of_head");
  z_menton_ = std::min(z_tragion_ + 20 - D("menton_sellion_length"), stature - 190);
  // The thigh is measured this far below the crotch, where the thighs stand
  // clear of each other and of the seam with the trunk.
  furrow_drop_ = 0.015 * stature;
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
  const Section hip =
      FitSection(std::max(0.5 * D("hip_breadth"), thigh_outer_at_furrow_ + 4), 0.42 * D("buttock_depth"),
                 0.58 * D("buttock_depth"), 0.97 * D(kHipGirth), 2.0, 2.8)
          .Scaled(c.hip_scale);
  const Section waist = FitSection(0.5 * D("waist_breadth"), 0.55 * D("waist_depth"), 0.45 * D("waist_depth"),
                                   D(kWaistGirth), 2.0, 2.7)
                            .Scaled(c.waist_scale);
  // Women: the trunk under the bust; the breasts below make up the rest.
  const double chest_depth = D("chest_depth");
  const Section chest = female ? FitSection(0.48 * D("chest_breadth"), 0.40 * chest_depth, 0.40 * chest_depth,
                                            0.86 * D(kChestGirth), 2.0, 2.6)
                                     .Scaled(c.chest_scale)
                               : FitSection(0.5 * D("chest_breadth"), 0.5 * chest_depth, 0.5 * chest_depth,
                                            D(kChestGirth), 2.0, 2.7)
                                     .Scaled(c.chest_scale);

  const double y_shoulder = c.acromion_half_breadth - 12;
  const double x_shoulder = -0.04 * chest_depth;
  trunk_bottom_centre_x_ = 0;

  const double neck_side = neck_side_, neck_depth = neck_depth_;
  auto neck_axis_x = [&](double z) { return neck_top_.x() - (neck_top_.z() - z) * neck_axis_.x() / neck_axis_.z(); };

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
  add(z_crotch + 0.55 * (z_buttock_ - z_crotch), {hip.a * 0.97, hip.front * 0.92, hip.back * 0.95, hip.n}, 0);
  add(z_buttock_, hip, 0);
  hip_half_width_ = hip.a;
  const double w_upper_hip = female ? 0.35 : 0.45;
  add(z_buttock_ + 0.45 * (z_waist_ - z_buttock_),
      {Lerp(hip.a, waist.a, w_upper_hip), Lerp(hip.front, waist.front, 0.5), Lerp(hip.back, waist.back, 0.6),
       Lerp(hip.n, waist.n, 0.5)},
      0);
  add(z_waist_, waist, (female ? 0.05 : 0.03) * D("waist_depth"));
  const double w_rib = female ? 0.30 : 0.45;
  add(z_rib_,
      {Lerp(waist.a, chest.a, w_rib), Lerp(waist.front, chest.front, 0.5), Lerp(waist.back, chest.back, 0.55),
       Lerp(waist.n, chest.n, 0.5)},
      0.01 * D("waist_depth"));
  add(z_chest_, chest, 0);
  // The latissimus makes the trunk widest just under the armpits.
  add(z_axilla_, {(female ? 1.0 : 1.03) * chest.a, chest.front * 0.95, chest.back * 1.0, chest.n}, -5);
  trunk_half_width_at_axilla_ = (female ? 1.0 : 1.03) * chest.a;
  // Above the armpits the thorax narrows and its front curves back to the
  // sternal notch; trapezius and deltoids (below) make the shoulders.
  const double z_shoulder = std::min(D("acromion_height"), z_suprasternale_) - 25;
  add(z_shoulder, {0.86 * chest.a, chest.front * 0.78, chest.back * 0.93, 2.3}, x_shoulder - 3);
  {
    const double z = z_suprasternale_ + 5;
    add(z, {0.62 * chest.a, chest.front * 0.60, chest.back * 0.80, 2.2}, x_shoulder - 5);
  }
  // The top of the trunk stays under the cervicale, so that the back of the
  // neck is free above it; the neck and the trapezius blend it in.
  {
    const double z = z_cervicale_ - 22;
    const double cx = neck_axis_x(z);
    add(z, {1.25 * neck_side, 0.9 * neck_depth, 1.12 * neck_depth, 2.1}, cx);
  }
  {
    const double z = z_cervicale_ - 4;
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
    const double hb = D("hip_breadth") * c.hip_scale;
    const double rz = std::clamp(0.75 * (z_buttock_ - z_crotch) + 25, 45.0, 85.0);
    const double ry = 0.25 * hb, rx = 0.55 * ry;
    buttock_point_y_ = -0.2 * hb;
    const Eigen::Vector3d centre(-hip.back + rx - 6, 0.2 * hb, z_buttock_ - 0.2 * rz);
    const int left = AddEllipsoid(Ellipsoid(centre, {rx, ry, rz}), kPartTorso, kMargin);
    const int right = AddEllipsoid(Ellipsoid(Side(centre, -1), {rx, ry, rz}), kPartTorso, kMargin);
    AddStep(AddChain({left}, {0}), AddChain({right}, {0}), 10, 45);
  }
  // Bust (women): two teardrops on the chest reaching the measured chest depth.
  if (female) {
    const double s = c.chest_scale;
    const double breadth = D("chest_breadth") * s;
    const double r = 0.26 * breadth;
    const double bust_x = chest_depth * s - chest.back;
    chest_point_y_ = 0.34 * breadth;
    // A teardrop: from high on the chest wall, inside it, down and forwards to
    // a round lower pole whose front is the bust point.
    const Eigen::Vector3d top(chest.front * 0.50, 0.85 * chest_point_y_, z_chest_ + 1.0 * r);
    const Eigen::Vector3d pole(bust_x - 0.62 * r, 1.04 * chest_point_y_, z_chest_ - 0.05 * r);
    // r1 across (e1 ~ y), r2 front-back.
    const std::vector<SegmentKnot> knots = {{0, 0.45 * r, 0.20 * r}, {0.6, 0.88 * r, 0.50 * r}, {1, 1.0 * r, 0.62 * r}};
    const int left = AddSegment(TaperedSegment(top, pole, Eigen::Vector3d::UnitY(), knots), kPartTorso, kMargin);
    const int right =
        AddSegment(TaperedSegment(Side(top, -1), Side(pole, -1), -Eigen::Vector3d::UnitY(), Mirrored(knots, -1)),
                   kPartTorso, kMargin);
    AddStep(AddChain({left}, {0}), AddChain({right}, {0}), 15, 40);
  } else {
    chest_point_y_ = 0.33 * D("chest_breadth") * c.chest_scale;
  }
  // Trapezius: from the side of the neck down and out to the acromion; its top
  // is the shoulder line.
  {
    const double z_acromion = D("acromion_height");
    // It starts low on the side of the neck, so the neck's tape plane clears it.
    const Eigen::Vector3d from(neck_axis_x(z_cervicale_) - 10, 0.55 * neck_side, z_cervicale_ - 45);
    const Eigen::Vector3d to(x_shoulder - 5, y_shoulder - 22, z_acromion - 24);
    const std::vector<SegmentKnot> knots = {{0, 48, 32}, {0.5, 50, 30}, {1, 46, 28}};
    int ids[2];
    for (int side : {+1, -1}) {
      ids[side > 0 ? 0 : 1] = AddSegment(TaperedSegment(Side(from, side), Side(to, side), Eigen::Vector3d::UnitX(),
                                                        Mirrored(knots, side)),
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
  const double neck_girth = D(kNeckGirth) * controls_.neck_scale;
  neck_side_ = neck_girth / EllipsePerimeter(1.0, 0.92);
  neck_depth_ = 0.92 * neck_side_;
  // The lean and the tape's place follow the target, not the fitting control,
  // so that fitting the girth does not move the plane it is measured in.
  const double b = 0.92 * D(kNeckGirth) / EllipsePerimeter(1.0, 0.92);
  const double rise = (z_cervicale_ + 15) - (z_menton_ - 15) + 6;
  const double tilt = std::clamp(std::atan2(rise, 2 * b), 12 * kDegToRad, 30 * kDegToRad);
  neck_axis_ = Eigen::Vector3d(std::sin(tilt), 0, std::cos(tilt));
  head_length_ = D("head_length");
  head_centre_x_ = -0.04 * D("chest_depth") + 14;
  neck_top_ = Eigen::Vector3d(head_centre_x_ - 0.13 * head_length_, 0, z_menton_ + 8);
  // Just below the laryngeal prominence, about half way up the front of the
  // neck, within that window.
  const double lo = std::max(z_suprasternale_ + 25, z_cervicale_ + 15 - 2 * b * std::tan(tilt));
  const double hi = z_menton_ - 15;
  const double tape_front_z = lo <= hi ? std::clamp(z_suprasternale_ + 0.55 * (z_menton_ - z_suprasternale_), lo, hi) : hi;
  const double tape_axis_z = tape_front_z + b * std::sin(tilt);
  neck_tape_centre_ = neck_top_ - (neck_top_.z() - tape_axis_z) / std::cos(tilt) * neck_axis_;
}

void BodyShape::BuildHeadAndNeck() {
  const ShapeControls& c = controls_;
  const double stature = c.head_top_z;
  const double neck_side = neck_side_, neck_depth = neck_depth_;
  const double L = head_length_, B = D("head_breadth");
  const Eigen::Vector3d neck_top = neck_top_;
  const double tilt = std::atan2(neck_axis_.x(), neck_axis_.z());
  const Eigen::Vector3d front(std::cos(tilt), 0, -std::sin(tilt));  // perpendicular to the axis, forwards
  const double bottom_z = z_suprasternale_ - 25;
  const Eigen::Vector3d neck_bottom = neck_top - (neck_top.z() - bottom_z) / std::cos(tilt) * neck_axis_;
  const double length = (neck_top - neck_bottom).norm();
  const double t_tape = (neck_tape_centre_ - neck_bottom).norm() / length;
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
  const double girth_scale = D("head_girth") / EllipsePerimeter(0.5 * L, 0.5 * B);
  const double ax = 0.5 * L * girth_scale, ay = 0.5 * B * girth_scale;
  const double z_centre = z_tragion_ + 0.30 * (stature - z_tragion_);
  const double x0 = head_centre_x_;
  std::vector<int> members;
  std::vector<double> blends;
  auto member = [&](int id, double blend) {
    members.push_back(id);
    blends.push_back(blend);
  };
  member(AddEllipsoid(Ellipsoid({x0, 0, z_centre}, {ax, ay, stature - z_centre}), kPartHead, kMargin), 0);
  const double z_sellion = z_tragion_ + 20;
  const double face_height = z_sellion - z_menton_;
  // The face: one vertical tapered solid from the brow to the chin, wide at the
  // cheekbones (bizygomatic breadth ~ 0.92 head breadth), narrowing over the
  // jaw (bigonial ~ 0.75) to a round chin, its front set forwards (r1 front-back
  // with o1 its centre's forward offset, r2 across).
  {
    const double chin_round = 0.09 * L;
    // Leaning forwards a little, so the jaw line rises from the chin to the ear.
    const Eigen::Vector3d from(x0 - 0.04 * L, 0, z_sellion + 0.12 * face_height);
    const Eigen::Vector3d to(x0 + 0.10 * L, 0, z_menton_ + chin_round);
    lower_face_centre_ = Eigen::Vector3d(x0 + 0.22 * L, 0, z_menton_ + 0.30 * face_height);
    member(AddSegment(TaperedSegment(from, to, Eigen::Vector3d::UnitX(),
                                     {{0, 0.31 * L, 0.45 * B, 0.21 * L},
                                      {0.35, 0.31 * L, 0.46 * B, 0.17 * L},
                                      {0.68, 0.26 * L, 0.38 * B, 0.15 * L},
                                      {1, 0.18 * L, 0.21 * B, 0.16 * L}},
                                     1.0, chin_round / (0.18 * L)),
                      kPartHead, kMargin),
           26);
  }
  member(AddSegment(TaperedSegment({x0 + 0.49 * L, 0, z_sellion - 2}, {x0 + 0.49 * L + 14, 0, z_sellion - 0.40 * face_height},
                                   Eigen::Vector3d::UnitY(), {{0, 5, 5}, {0.75, 10, 8}, {1, 10, 7}}),
                    kPartHead, kMargin),
         7);
  for (int side : {+1, -1}) {
    const Eigen::Matrix3d tip = Eigen::AngleAxisd(-15 * kDegToRad, Eigen::Vector3d::UnitY()).toRotationMatrix();
    member(AddEllipsoid(Ellipsoid(Side({x0 - 0.06 * L, ay - 6, z_tragion_ + 8}, side), {13, 8, 29}, tip), kPartHead,
                        kMargin),
           6);
  }
  AddStep(AddChain(members, blends), -1, 0, 14);
}

void BodyShape::BuildArm(int side) {
  const ShapeControls& c = controls_;
  const double s = std::sin(arm_angle_), co = std::cos(arm_angle_);
  const Eigen::Vector3d d(0, s, -co);  // left arm, shoulder to wrist
  const double y_joint = c.acromion_half_breadth - 12;
  const double deltoid = std::clamp(0.5 * D("bideltoid_breadth") - y_joint, 40.0, 68.0);
  // The humeral head sits about 40 mm under the acromion; the deltoid caps it
  // (its top cap is flattened to about level with the acromion).
  const Eigen::Vector3d shoulder(-0.04 * D("chest_depth"), y_joint, D("acromion_height") - 40);
  const double upper = c.arm_scale * D("upper_arm_length"), fore = c.arm_scale * D("forearm_length");
  const Eigen::Vector3d elbow = shoulder + upper * d, wrist = elbow + fore * d;
  if (side > 0) {
    shoulder_joint_left_ = shoulder;
    elbow_left_ = elbow;
    wrist_left_ = wrist;
    arm_direction_left_ = d;
  }
  const double biceps = 0.90 * D("biceps_girth_flexed") / (2 * M_PI);  // relaxed
  const double forearm = 0.93 * D("forearm_girth_flexed") / (2 * M_PI);
  const double elbow_r = 0.88 * forearm;
  const double wrist_r = D("wrist_girth") / (2 * M_PI);
  // The deltoid bulges outwards; on the inner side the arm must leave the side
  // of the trunk above the chest's measuring level, so that the armpit opens
  // there: its inner half-thickness m at the top satisfies
  //   y_joint + (z_joint - z_clear) tan a - m / cos a >= trunk half-width + gap.
  const double z_clear = std::max(z_axilla_, z_chest_ + 30);
  const double inner = std::clamp(co * (y_joint - trunk_half_width_at_axilla_ - 12 + (shoulder.z() - z_clear) * s / co),
                                  25.0, deltoid);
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
  const double hand_length = D("hand_length"), hand_breadth = D("hand_breadth");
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
  const int upper_id = AddSegment(TaperedSegment(Side(shoulder, side), Side(elbow, side), x, Mirrored(upper_knots, side), 0.7, 1.0),
                                  side > 0 ? kPartUpperArmLeft : kPartUpperArmRight, kMargin);
  const int fore_id = AddSegment(TaperedSegment(Side(elbow, side), Side(wrist, side), x, fore_knots),
                                 side > 0 ? kPartForearmLeft : kPartForearmRight, kMargin);
  // The fingertips round off over twice the fingers' half-thickness.
  const int hand_id = AddSegment(TaperedSegment(Side(wrist, side), Side(hand_end, side), x, Mirrored(hand_knots, side),
                                                1.0, 2.0),
                                 side > 0 ? kPartHandLeft : kPartHandRight, kMargin);
  // Thumb: from the front edge of the palm near the wrist, forwards and down.
  const Eigen::Vector3d palm_normal = d.cross(x);  // towards the body for the left hand
  const Eigen::Vector3d base = wrist + 0.12 * hand_length * d + 0.25 * hand_breadth * x + 6 * palm_normal;
  const Eigen::Vector3d direction = (0.82 * d + 0.45 * x + 0.30 * palm_normal).normalized();
  const int thumb_id = AddSegment(TaperedSegment(Side(base, side), Side(base + 0.30 * hand_length * direction, side),
                                                 Side(palm_normal, side), {{0, 12, 11}, {0.6, 10.5, 9.5}, {1, 9, 8.5}}),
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
  z_hip_ = z_crotch + std::max(D("trochanter_height") - D(kCrotchHeight), 30.0) - 10;
  const double thigh = D(kThighGirth) * c.thigh_scale;
  // High on the thigh the section is deeper than wide (the thighs press together).
  thigh_side_ = thigh / EllipsePerimeter(1.0, 1.25);
  thigh_depth_ = 1.25 * thigh_side_;
  const double z_furrow = z_crotch - furrow_drop_;
  const double tan_leg = std::tan(leg_angle_);
  // Hip joints a quarter of the hip breadth from the midline, or further when
  // needed for the thighs to clear each other by 10 mm at the gluteal furrow
  // (a tape must pass between them).
  y_hip_ = std::max(0.25 * D("hip_breadth") + 2, thigh_side_ + 5 - (z_hip_ - z_furrow) * tan_leg);
  thigh_outer_at_furrow_ = y_hip_ + (z_hip_ - z_furrow) * tan_leg + thigh_side_;
}

void BodyShape::BuildLeg(int side) {
  const ShapeControls& c = controls_;
  const double z_crotch = c.crotch_z;
  const double z_hip = z_hip_;
  const double z_knee = D("knee_height") - 5, z_ankle = D("ankle_height") + 5;
  const double thigh_side = thigh_side_, thigh_depth = thigh_depth_;
  const double z_furrow = z_crotch - furrow_drop_;
  const double y_hip = y_hip_;
  const Eigen::Vector3d d(0, std::sin(leg_angle_), -std::cos(leg_angle_));
  const Eigen::Vector3d hip(0, y_hip, z_hip);
  const Eigen::Vector3d knee = hip + (z_hip - z_knee) / std::cos(leg_angle_) * d;
  const Eigen::Vector3d ankle = hip + (z_hip - z_ankle) / std::cos(leg_angle_) * d;
  if (side > 0) {
    hip_joint_left_ = hip;
    knee_left_ = knee;
    ankle_left_ = ankle;
    leg_direction_left_ = d;
  }
  const double t_furrow = std::clamp((z_hip - z_furrow) / (z_hip - z_knee), 0.05, 0.4);
  const double lower_thigh = D("lower_thigh_girth") / (2 * M_PI);
  const double furrow_r = 0.5 * (thigh_side + thigh_depth);
  const double mid = 0.52 * furrow_r + 0.48 * lower_thigh;
  // r1 front-back, r2 across.
  // At the hip joint the thigh is still inside the pelvis: slimmer and set
  // back, so that at the buttock level the hips, not the thighs, are outermost.
  // On the outside, though, it already reaches the line of the hip above.
  const double outer_top = std::clamp(hip_half_width_ - y_hip - 2, 0.8 * thigh_side, 1.25 * thigh_side);
  const double inner_top = 0.75 * thigh_side;
  const std::vector<SegmentKnot> thigh_knots = {{0, 0.82 * thigh_depth, 0.5 * (outer_top + inner_top),
                                                 -0.12 * thigh_depth, -0.5 * (outer_top - inner_top)},
                                                {t_furrow, thigh_depth, thigh_side},
                                                {0.55, 1.06 * mid, 0.96 * mid},
                                                {0.88, 1.02 * lower_thigh, 0.98 * lower_thigh},
                                                {1, 0.98 * lower_thigh, 0.86 * lower_thigh}};
  const double calf = D("calf_girth") / (2 * M_PI), ankle_r = D("ankle_girth") / (2 * M_PI);
  // The knee is narrow across and deep; the calf bulges backwards.
  const std::vector<SegmentKnot> shank_knots = {{0, 0.98 * lower_thigh, 0.86 * lower_thigh},
                                                {0.30, 1.08 * calf, 0.92 * calf, -0.12 * calf},
                                                {0.65, 0.80 * calf, 0.74 * calf, -0.05 * calf},
                                                {0.88, 1.05 * ankle_r, 0.95 * ankle_r},
                                                {1, 1.10 * ankle_r, 1.05 * ankle_r}};
  // Foot along its axis, toes out by 7 degrees: r1 half height, r2 half width,
  // o1 height of the section's centre; cut flat by the floor.
  const double foot_length = D("foot_length"), foot_breadth = D("foot_breadth"), heel = D("heel_breadth");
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
  const int thigh_id =
      AddSegment(TaperedSegment(Side(hip, side), Side(knee, side), x, Mirrored(thigh_knots, side), 0.6, 1.0),
                 side > 0 ? kPartThighLeft : kPartThighRight, kMargin);
  const int shank_id = AddSegment(TaperedSegment(Side(knee, side), Side(ankle, side), x, shank_knots),
                                  side > 0 ? kPartShankLeft : kPartShankRight, kMargin);
  TaperedSegment foot(Side(heel_end, side), Side(toe_end, side), Eigen::Vector3d::UnitZ(), Mirrored(foot_knots, side));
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

Landmarks BodyShape::ComputeLandmarks() const {
  Landmarks out;
  auto put = [&](const std::string& name, const Eigen::Vector3d& start, const Eigen::Vector3d& direction,
                 double max_distance = 400) {
    const auto hit = CastRay(start, direction.normalized(), max_distance);
    if (!hit) throw InternalError("body generator: landmark " + name + " not found on the surface");
    out[name] = *hit;
    return *hit;
  };
  const double top = controls_.head_top_z;
  put("vertex", {head_centre_x_, 0, top + 50}, -Eigen::Vector3d::UnitZ());
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX();
  for (int side : {+1, -1}) {
    const std::string suffix = side > 0 ? "_left" : "_right";
    put("acromion" + suffix, {shoulder_joint_left_.x(), side * controls_.acromion_half_breadth, top},
        -Eigen::Vector3d::UnitZ(), 1000);
    const Eigen::Vector3d d = arm_direction_left_;
    const Eigen::Vector3d lateral(0, d.z() * -1, d.y());  // perpendicular to the arm, outwards and up
    put("radiale" + suffix, Side(elbow_left_ + 0.02 * (wrist_left_ - elbow_left_), side), Side(lateral, side));
    put("stylion" + suffix, Side(wrist_left_, side), x);
    put("chest_point" + suffix, {0, side * chest_point_y_, z_chest_}, x);
    // The armpit's apex: the highest point of the gap between the arm and the
    // side of the trunk, where rays cast up from below it stop highest (where
    // the arm touches the trunk, the top of the gap is the bottom of the contact).
    {
      const double x0 = shoulder_joint_left_.x(), z0 = z_chest_ - 250;
      std::optional<Eigen::Vector3d> apex;
      auto probe = [&](double y) {
        const Eigen::Vector3d start(x0, side * y, z0);
        if (Evaluate(start) < 0) return;  // inside the trunk or the arm
        const auto hit = CastRay(start, Eigen::Vector3d::UnitZ(), 800);
        if (hit && hit->z() < shoulder_joint_left_.z() && (!apex || hit->z() > apex->z())) apex = *hit;
      };
      for (double y = trunk_half_width_at_axilla_ - 40; y <= shoulder_joint_left_.y() + 20; y += 3) probe(y);
      if (apex) {
        const double y_best = std::abs(apex->y());
        for (double y = y_best - 3; y <= y_best + 3; y += 0.5) probe(y);
      } else {
        // No gap under the shoulder at all: along the bisector of arm and trunk side.
        const double half = 0.5 * arm_angle_;
        apex = CastRay(Side(shoulder_joint_left_, side), {0, side * std::sin(half), -std::cos(half)}, 400);
      }
      if (!apex) throw InternalError("body generator: landmark axilla" + suffix + " not found on the surface");
      out["axilla" + suffix] = *apex;
    }
    put("knee" + suffix, Side(knee_left_, side), x);
    put("lateral_malleolus" + suffix, Side(ankle_left_, side), Side(Eigen::Vector3d::UnitY(), side));
  }
  put("omphalion", {0, 0, z_waist_}, x);
  put("buttock_point", {0, buttock_point_y_, z_buttock_}, -x);
  put("neck_front", neck_tape_centre_, Eigen::Vector3d(neck_axis_.z(), 0, -neck_axis_.x()));
  put("neck_back", neck_tape_centre_, Eigen::Vector3d(-neck_axis_.z(), 0, neck_axis_.x()));
  const double neck_x_at = neck_tape_centre_.x() - (neck_tape_centre_.z() - z_cervicale_) * neck_axis_.x() / neck_axis_.z();
  put("cervicale", {neck_x_at, 0, z_cervicale_}, -x);
  put("suprasternale", {neck_x_at, 0, z_suprasternale_}, x);
  put("submental", lower_face_centre_, {0.35, 0, -1});

  // Crotch: the lowest point of the trunk's underside between the legs (where an
  // anthropometer pushed up between the thighs stops), by a search along x.
  auto crotch_at = [&](double cx) {
    const auto hit = CastRay({cx, 0, 1}, Eigen::Vector3d::UnitZ(), 2000);
    return hit ? *hit : Eigen::Vector3d(cx, 0, kFar);
  };
  Eigen::Vector3d crotch = crotch_at(trunk_bottom_centre_x_);
  for (double cx = trunk_bottom_centre_x_ - 60; cx <= trunk_bottom_centre_x_ + 60; cx += 6) {
    const Eigen::Vector3d c = crotch_at(cx);
    if (c.z() < crotch.z()) crotch = c;
  }
  for (double cx = crotch.x() - 5; cx <= crotch.x() + 5; cx += 1) {
    const Eigen::Vector3d c = crotch_at(cx);
    if (c.z() < crotch.z()) crotch = c;
  }
  if (crotch.z() >= kFar) throw InternalError("body generator: no crotch between the legs");
  out[kLandmarkCrotch] = crotch;
  // Gluteal furrow: the back of the right thigh, furrow_drop below the crotch.
  const double z_furrow = crotch.z() - furrow_drop_;
  const Eigen::Vector3d hip = Side(hip_joint_left_, -1), leg = Side(leg_direction_left_, -1);
  const Eigen::Vector3d on_axis = hip + (hip.z() - z_furrow) / -leg.z() * leg;
  put(kLandmarkGlutealFurrowRight, on_axis, -x);
  {
    const Eigen::Vector3d left_axis = hip_joint_left_ + (hip_joint_left_.z() - z_furrow) / -leg_direction_left_.z() * leg_direction_left_;
    put("gluteal_furrow_left", left_axis, -x);
  }
  return out;
}

}  // namespace polescan
