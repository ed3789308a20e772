// What the simulated cameras look at: a closed triangle mesh in the subject
// frame (which is the world frame when the subject does not sway) and the
// reflectance of its surface.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "polescan/bundle/capture_bundle.h"
#include "polescan/mesh/triangle_mesh.h"

namespace polescan {

// Reflectance of a surface point (Lambertian).
struct SurfaceReflectance {
  Eigen::Vector3d rgb = Eigen::Vector3d::Constant(0.5);  // under white light, 0..1 per channel
  double laser = 0.5;       // in the 650 nm band of the paper's red laser scanners
  bool skin = false;        // skin scatters light under its surface (BlurOptions::subsurface_*)
  bool calibration_target = false;
};

// The camera pixel's footprint on the surface: the surface displacement of one
// pixel step along the image columns (u) and rows (v), in the subject frame.
// Printed patterns are box-filtered over it, like a real sensor integrates.
struct Footprint {
  Eigen::Vector3d du = Eigen::Vector3d::Zero();
  Eigen::Vector3d dv = Eigen::Vector3d::Zero();
};

class Subject {
 public:
  virtual ~Subject() = default;
  const TriangleMesh& mesh() const { return mesh_; }
  CaptureKind kind() const { return kind_; }
  const std::string& description() const { return description_; }
  // Reflectance at a surface point of a face, box-filtered over the footprint.
  virtual SurfaceReflectance Reflectance(const Eigen::Vector3d& point, int face, const Footprint& footprint) const = 0;
  // Ground truth beyond the mesh (measurements, target points), written beside the capture.
  virtual nlohmann::json TruthJson() const { return nlohmann::json::object(); }
  // Height of the subject's centre of mass above the floor, mm (for sway).
  virtual double CentreOfMassHeight() const;

 protected:
  TriangleMesh mesh_;
  CaptureKind kind_ = CaptureKind::kSubject;
  std::string description_;
};

// Skin: a tone and a smooth spatial variation (freckles, vessels, shading of
// tone at the scale of centimetres), dark hair on the top of the head when
// the mesh has body-part labels.
struct SkinOptions {
  // Reflectance under white light, R G B; default a light skin tone.
  Eigen::Vector3d rgb = Eigen::Vector3d(0.62, 0.45, 0.37);
  double laser = 0.60;          // reflectance at 650 nm (light skin 0.55-0.65, dark skin 0.25-0.35)
  double variation = 0.08;      // relative RMS spatial variation of the reflectance
  double hair_reflectance = 0.06;  // dark hair, at 650 nm and white light alike
  bool subsurface = true;       // false: a matte surface without subsurface scattering (paper, plaster, a test board)
  std::uint64_t seed = 1;       // of the spatial variation
};

// `hair_label` >= 0: vertices with that label above `hair_above_z_mm` are hair.
std::unique_ptr<Subject> MakeSkinSubject(TriangleMesh mesh, const SkinOptions& options, std::string description,
                                         nlohmann::json truth = nlohmann::json::object(), int hair_label = -1,
                                         double hair_above_z_mm = 1e9);

// A ChArUco-style chart: squares of a checkerboard, every white square holding
// an ArUco marker (OpenCV DICT_4X4_1000, ids in row-major order of the white
// squares). Its calibration points are the inner corners of the checkerboard.
struct ChartLayout {
  int columns = 16;            // squares along s
  int rows = 22;               // squares along t
  double square_s_mm = 81.5;   // square size along s
  double square_t_mm = 81.8;   // square size along t
  double marker_fraction = 0.7;  // marker side / smaller square side
  double black = 0.15;         // reflectance of the print (white light and laser alike)
  double white = 0.85;
  bool wraps = false;          // s wraps around (a cylinder): column 0 follows the last
  // Reflectance averaged over the chart rectangle [s0, s1] x [t0, t1].
  double AverageReflectance(double s0, double s1, double t0, double t1) const;
  double Reflectance(double s, double t) const;
};

// The paper's calibration cylinder (415 mm diameter, 1800 mm high) standing
// on the floor at the rig centre, its chart wrapped around it.
struct CylinderTargetOptions {
  double diameter_mm = 415;
  double height_mm = 1800;
  int columns = 26;            // chart squares around (50.1 mm arcs)
  int rows = 36;               // chart squares up (50.0 mm)
  int facets = 720;            // mesh facets around (chord error 0.002 mm)
  Eigen::Vector2d position_mm = Eigen::Vector2d::Zero();
  double rotation_deg = 0;     // about +Z
};
std::unique_ptr<Subject> MakeCylinderTarget(const CylinderTargetOptions& options);

// A planar ChArUco board, 8 x 6 squares of 60 mm, 10 mm thick.
struct BoardTargetOptions {
  int columns = 8;
  int rows = 6;
  double square_mm = 60;
  Rigid3d world_from_board;  // board frame: chart in the z = 0 plane, x along columns, y along rows, +z towards the cameras
};
std::unique_ptr<Subject> MakeBoardTarget(const BoardTargetOptions& options);

// The pose of board view `variant` (0..11) in front of a camera at
// `world_from_camera`, `distance_mm` away, its centre on the optical axis:
// frontal, then tilted and turned.
Rigid3d BoardPoseInFrontOf(const Rigid3d& world_from_camera, double distance_mm, int variant,
                           const BoardTargetOptions& board);

}  // namespace polescan
