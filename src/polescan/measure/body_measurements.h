// Body measurement definitions on a closed triangle mesh in the world frame:
// millimetres, +Z up, the subject standing on z = 0, facing +X, left side
// towards +Y. The same definitions measure the body generator's truth and
// (later) reconstructed and fitted bodies, so they use only a mesh and named
// surface landmarks, never a generator's internals.
//
//   const BodyMeasurements m = MeasureBody(mesh, landmarks, BodyMeasurementKeys(Sex::kFemale));
//   double waist = m.values_mm.at("waist_girth");
//
// docs/measurements.md lists the same definitions as a reference table.
//
// Girths are what a tape pulled taut reads: the perimeter of the convex hull
// of the selected slice contour(s) (slice.h). A contour is selected by a
// reference point: the contour enclosing it, else the nearest one.
//
// Keys (snake_case, as in measurement and truth JSON), with the ISO 8559-1 /
// ISO 7250-1 measurement and the ANSUR II variable each one reproduces:
//
//   stature          ISO 7250-1 stature (body height); ANSUR stature.
//                    The highest point of the mesh (the vertex of the head).
//   chest_girth      ISO 8559-1 chest girth (men) / bust girth (women); ANSUR
//                    chestcircumference. Horizontal plane at the mean height of
//                    chest_point_left and chest_point_right (nipples; bust
//                    points for women); the trunk contour(s) around those points,
//                    cut at the vertical planes through axilla_left and
//                    axilla_right perpendicular to the lateral axis: the tape
//                    passes under the armpits, so an arm that touches the chest
//                    is left out (with the arms clear of the chest the cut
//                    removes nothing).
//   waist_girth      ANSUR waistcircumference, which ANSUR II takes at the
//                    omphalion (ISO 8559-1 waist girth is at the natural waist,
//                    usually higher). Horizontal plane through omphalion; the
//                    contour around it.
//   hip_girth        ISO 8559-1 hip girth; ANSUR buttockcircumference.
//                    Horizontal plane through buttock_point (the maximum
//                    posterior protrusion of the buttocks); the contours around
//                    buttock_point and its mirror image in the midsagittal
//                    plane (one trunk contour above the crotch, both thighs below).
//   neck_girth       ISO 8559-1 neck girth; ANSUR neckcircumference: just below
//                    the laryngeal prominence, perpendicular to the long axis of
//                    the neck. The plane through neck_front (just below the
//                    laryngeal prominence) and neck_back that contains the
//                    lateral axis; the contour around their midpoint.
//   thigh_girth      ISO 8559-1 thigh girth; ANSUR thighcircumference, at the
//                    lowest point of the gluteal furrow, right thigh. Horizontal
//                    plane through gluteal_furrow_right; the contour around it,
//                    cut at the midsagittal plane (a tape passes between thighs
//                    that touch). ANSUR holds the tape perpendicular to the thigh
//                    axis; in the standing A-pose that axis is within a few
//                    degrees of vertical (cos 8 deg = 0.990).
//   crotch_height    ISO 7250-1 crotch height; ANSUR crotchheight. The
//                    first surface hit of a vertical ray going up from below the
//                    mesh at the (x, y) of the crotch landmark.
//   arm_length       ANSUR acromionradialelength + radialestylionlength (the
//                    ISO 7250-1 upper-arm and forearm lengths, right side):
//                    |acromion_right - radiale_right| + |radiale_right - stylion_right|.
//   shoulder_breadth ISO 7250-1 shoulder (biacromial) breadth; ANSUR
//                    biacromialbreadth: |acromion_left - acromion_right|.
//   cervicale_height ISO 7250-1 / ISO 8559-1 cervicale height; ANSUR
//                    cervicaleheight. The height of cervicale above the floor
//                    (the lowest point of the mesh).
//   waist_height     ANSUR waistheightomphalion (ISO 8559-1 waist height is
//                    taken at the natural waist, usually higher, as for
//                    waist_girth). The height of omphalion above the floor
//                    (the lowest point of the mesh).
//   under_bust_girth ISO 8559-1 under-bust girth; ANSUR II has no such
//                    variable. Women only: BodyMeasurementKeys(Sex::kMale)
//                    leaves it out (a man has no inframammary fold to place the
//                    tape at, and a girth at some other level would not be this
//                    measurement). Horizontal plane at the mean height of
//                    inframammary_fold_left and inframammary_fold_right; the
//                    trunk contour(s) around those points, cut under the arms
//                    as for chest_girth.
//   knee_girth       ISO 8559-1 knee girth; ANSUR II has no such variable
//                    (lowerthighcircumference is taken on the thigh just above
//                    the knee). Right leg, the plane through knee_right
//                    (mid-patella) perpendicular to the leg axis; the contour
//                    around knee_right, cut at the midsagittal plane.
//   calf_girth       ISO 8559-1 calf girth; ANSUR calfcircumference. Right leg,
//                    the largest girth over the planes perpendicular to the leg
//                    axis through the points 20 % to 50 % of the way down the
//                    axis, from lateral_femoral_epicondyle_right to
//                    lateral_malleolus_right (the belly of the calf lies at
//                    about 30 %; the range keeps the knee and the ankle out).
//                    Each plane takes the contour around its point, cut at the
//                    midsagittal plane. On a leg whose girth falls all the way
//                    from the knee (no calf bulge) the maximum is at 20 %.
//                    ANSUR holds the tape horizontal on a leg standing upright;
//                    in the A-pose the plane tilts with the spread leg.
//   ankle_girth      ISO 8559-1 ankle girth; ANSUR anklecircumference. Right
//                    leg, the smallest girth above the malleoli: as calf_girth,
//                    over the points 0 % to 35 % of the way up the axis, from
//                    lateral_malleolus_right to
//                    lateral_femoral_epicondyle_right.
//   upper_arm_girth  ISO 8559-1 upper arm girth, arm relaxed and straight;
//                    ANSUR II has only bicepscircumferenceflexed, taken over
//                    the contracted biceps (elbow bent, fist clenched), which
//                    reads more (the body generator builds the relaxed arm at
//                    0.90 of it). Right arm, the plane through the midpoint of
//                    acromion_right and radiale_right perpendicular to the
//                    upper-arm axis; the contour around the midpoint, cut at the
//                    vertical plane through axilla_right perpendicular to the
//                    lateral axis (a trunk that touches the arm is left out).
//   wrist_girth      ISO 8559-1 wrist girth; ANSUR wristcircumference. Right
//                    arm, the plane through stylion_right perpendicular to the
//                    forearm axis; the contour around stylion_right, cut as for
//                    upper_arm_girth.
//
// The lateral axis is the horizontal direction from acromion_right to
// acromion_left; the midsagittal plane passes through the crotch landmark
// perpendicular to it. Limb axes run between landmarks: the upper-arm axis
// from acromion_right to radiale_right (both on the outer side of the
// abducted arm), the forearm axis from radiale_right to stylion_right (the
// radius: outer side at the elbow, thumb side at the wrist, so with the palm
// towards the thigh the line leans about 13 degrees off the forearm's centre
// line, which changes the wrist's girth by under 1 %), the leg axis from
// lateral_femoral_epicondyle_right to lateral_malleolus_right (both on the
// outer side of the leg; knee_right, on its front, would tilt the axis about
// 10 degrees and add about 1 % to the leg girths).
// Searches (calf_girth, ankle_girth) step kGirthSearchStepMm along the axis,
// then kGirthSearchRefineMm within one step of the best plane.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "polescan/measure/sex.h"
#include "polescan/measure/slice.h"
#include "polescan/mesh/triangle_mesh.h"

namespace polescan {

// Named surface points, world frame, mm.
using Landmarks = std::map<std::string, Eigen::Vector3d>;

// Measurement keys.
inline constexpr char kStature[] = "stature";
inline constexpr char kChestGirth[] = "chest_girth";
inline constexpr char kWaistGirth[] = "waist_girth";
inline constexpr char kHipGirth[] = "hip_girth";
inline constexpr char kNeckGirth[] = "neck_girth";
inline constexpr char kThighGirth[] = "thigh_girth";
inline constexpr char kCrotchHeight[] = "crotch_height";
inline constexpr char kArmLength[] = "arm_length";
inline constexpr char kShoulderBreadth[] = "shoulder_breadth";
inline constexpr char kCervicaleHeight[] = "cervicale_height";
inline constexpr char kWaistHeight[] = "waist_height";
inline constexpr char kUnderBustGirth[] = "under_bust_girth";
inline constexpr char kKneeGirth[] = "knee_girth";
inline constexpr char kCalfGirth[] = "calf_girth";
inline constexpr char kAnkleGirth[] = "ankle_girth";
inline constexpr char kUpperArmGirth[] = "upper_arm_girth";
inline constexpr char kWristGirth[] = "wrist_girth";

// Landmark names used by the definitions above.
inline constexpr char kLandmarkChestPointLeft[] = "chest_point_left";    // nipple (men) / bust point (women)
inline constexpr char kLandmarkChestPointRight[] = "chest_point_right";
inline constexpr char kLandmarkOmphalion[] = "omphalion";                // centre of the navel
inline constexpr char kLandmarkButtockPoint[] = "buttock_point";         // maximum posterior protrusion
inline constexpr char kLandmarkNeckFront[] = "neck_front";               // just below the laryngeal prominence
inline constexpr char kLandmarkNeckBack[] = "neck_back";                 // back of the neck, same tape plane
inline constexpr char kLandmarkGlutealFurrowRight[] = "gluteal_furrow_right";  // lowest point of the furrow
inline constexpr char kLandmarkCrotch[] = "crotch";
inline constexpr char kLandmarkAcromionLeft[] = "acromion_left";
inline constexpr char kLandmarkAcromionRight[] = "acromion_right";
inline constexpr char kLandmarkRadialeRight[] = "radiale_right";         // head of the radius, elbow
inline constexpr char kLandmarkStylionRight[] = "stylion_right";         // tip of the radial styloid, wrist
inline constexpr char kLandmarkAxillaLeft[] = "axilla_left";             // apex of the armpit
inline constexpr char kLandmarkAxillaRight[] = "axilla_right";
inline constexpr char kLandmarkCervicale[] = "cervicale";               // tip of the spinous process of C7
// The crease where the breast's underside meets the chest wall, below the bust point (women).
inline constexpr char kLandmarkInframammaryFoldLeft[] = "inframammary_fold_left";
inline constexpr char kLandmarkInframammaryFoldRight[] = "inframammary_fold_right";
inline constexpr char kLandmarkKneeRight[] = "knee_right";               // front of the knee at mid-patella
inline constexpr char kLandmarkLateralMalleolusRight[] = "lateral_malleolus_right";  // outermost point of the ankle
// The outermost point of the femur's lateral epicondyle, at the outer side of the knee.
inline constexpr char kLandmarkLateralFemoralEpicondyleRight[] = "lateral_femoral_epicondyle_right";

// The search steps of calf_girth and ankle_girth along the leg axis, mm.
inline constexpr double kGirthSearchStepMm = 2.0;
inline constexpr double kGirthSearchRefineMm = 0.25;

// Every measurement key, in a fixed order (tables, reports): the nine the body
// generator fits (body_parameters.h TargetKeys()), then the others.
const std::vector<std::string>& BodyMeasurementKeys();
// The keys that apply to a body of `sex`: every key for women, every key but
// under_bust_girth for men.
const std::vector<std::string>& BodyMeasurementKeys(Sex sex);

struct BodyMeasurements {
  std::map<std::string, double> values_mm;  // the requested keys
  // The slices behind the girths, by measurement key (for reports and checks:
  // how many contours the plane cut, which were taken, the tape's path).
  std::map<std::string, Girth> girths;
};

// The measurements `keys` (any of BodyMeasurementKeys(), each once; usually
// BodyMeasurementKeys(sex)). Throws InputError naming an unknown key, a missing
// landmark ("landmarks: neck_front: missing") or a measurement that cannot be
// taken ("crotch_height: no surface above the crotch landmark").
BodyMeasurements MeasureBody(const TriangleMesh& mesh, const Landmarks& landmarks,
                             const std::vector<std::string>& keys);

// The single definitions, for other tools and tests.
double MeasureStature(const TriangleMesh& mesh);
// Where the vertical line through (x, y) meets the mesh's faces: z, ascending.
std::vector<double> VerticalLineHits(const TriangleMesh& mesh, double x, double y);
// The lowest z >= z_from where the vertical line through (x, y) meets a face, if any.
std::optional<double> FirstHitAbove(const TriangleMesh& mesh, double x, double y, double z_from);
double MeasureCrotchHeight(const TriangleMesh& mesh, const Landmarks& landmarks);
double MeasureArmLength(const Landmarks& landmarks);
double MeasureShoulderBreadth(const Landmarks& landmarks);
// The height of a landmark above the floor: its z (the world's floor is z = 0,
// as for stature and crotch height; not the mesh's lowest point, which on a
// fit may dip below the floor where the soles were unseen).
double MeasureHeightAboveFloor(const Landmarks& landmarks, const std::string& name);
// The measuring plane of neck_girth (through neck_front, containing neck_back
// and the lateral axis).
Plane NeckGirthPlane(const Landmarks& landmarks);

// A landmark by name; InputError "landmarks: <name>: missing" when absent.
const Eigen::Vector3d& RequireLandmark(const Landmarks& landmarks, const std::string& name);

}  // namespace polescan
