// Body measurement definitions on a closed triangle mesh in the world frame:
// millimetres, +Z up, the subject standing on z = 0, facing +X, left side
// towards +Y. The same definitions measure the body generator's truth and
// (later) reconstructed and fitted bodies, so they use only a mesh and named
// surface landmarks, never a generator's internals.
//
//   const BodyMeasurements m = MeasureBody(mesh, landmarks);
//   double waist = m.values_mm.at("waist_girth");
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
//
// The lateral axis is the horizontal direction from acromion_right to
// acromion_left; the midsagittal plane passes through the crotch landmark
// perpendicular to it.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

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

// The nine measurement keys, in a fixed order (tables, reports).
const std::vector<std::string>& BodyMeasurementKeys();

struct BodyMeasurements {
  std::map<std::string, double> values_mm;  // every key of BodyMeasurementKeys()
  // The slices behind the girths, by measurement key (for reports and checks:
  // how many contours the plane cut, which were taken, the tape's path).
  std::map<std::string, Girth> girths;
};

// Every measurement above. Throws InputError naming a missing landmark
// ("landmarks: neck_front: missing") or a measurement that cannot be taken
// ("crotch_height: no surface above the crotch landmark").
BodyMeasurements MeasureBody(const TriangleMesh& mesh, const Landmarks& landmarks);

// The single definitions, for other tools and tests.
double MeasureStature(const TriangleMesh& mesh);
// The lowest z >= z_from where the vertical line through (x, y) meets a face, if any.
std::optional<double> FirstHitAbove(const TriangleMesh& mesh, double x, double y, double z_from);
double MeasureCrotchHeight(const TriangleMesh& mesh, const Landmarks& landmarks);
double MeasureArmLength(const Landmarks& landmarks);
double MeasureShoulderBreadth(const Landmarks& landmarks);
// The measuring plane of neck_girth (through neck_front, containing neck_back
// and the lateral axis).
Plane NeckGirthPlane(const Landmarks& landmarks);

// A landmark by name; InputError "landmarks: <name>: missing" when absent.
const Eigen::Vector3d& RequireLandmark(const Landmarks& landmarks, const std::string& name);

}  // namespace polescan
