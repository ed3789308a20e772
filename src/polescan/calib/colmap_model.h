// A calibrated rig as a COLMAP sparse model in COLMAP's text format
// (cameras.txt, images.txt, points3D.txt; format/colmap-export.md), so that
// COLMAP and the tools that read its models can show, check or refine it.
//
//   ColmapModel model;
//   model.images.push_back({"P1-1", rangefinder.camera, rangefinder.world_from_camera, {}});
//   WriteColmapTextModel("work/S001/colmap", model);
//   const ColmapModel back = ReadColmapTextModel("work/S001/colmap");
//
// Everything in the structs is in polescan's conventions (millimetres; pixel
// centres at integer coordinates, src/polescan/geometry/camera_model.h;
// world_from_camera, src/polescan/geometry/rigid3.h). The conversion to
// COLMAP's (top-left pixel centre at (0.5, 0.5); camera_from_world as a
// quaternion and a translation; ids from 1) happens only inside the writer
// and the reader.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "polescan/geometry/camera_model.h"
#include "polescan/geometry/rigid3.h"

namespace polescan {

// The point_id of an observation that belongs to no point (COLMAP writes -1).
constexpr std::int64_t kNoColmapPoint = -1;

// A 2D point of an image: where it was seen, and which 3D point it is.
struct ColmapObservation {
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // polescan's pixel convention
  std::int64_t point_id = kNoColmapPoint;           // a ColmapPoint::id, or kNoColmapPoint
};

// One registered image with a camera of its own.
struct ColmapImage {
  std::string name;  // unique; no whitespace (COLMAP's text format splits on spaces)
  CameraModel camera;
  Rigid3d world_from_camera;  // mm
  // In order: an observation's index here is its POINT2D_IDX in tracks.
  std::vector<ColmapObservation> observations;
};

// A 3D point. Its track (which images saw it) is not stored here: it is every
// observation whose point_id is this id.
struct ColmapPoint {
  std::int64_t id = 0;  // >= 0, unique within the model
  Eigen::Vector3d world = Eigen::Vector3d::Zero();  // mm
  std::array<std::uint8_t, 3> rgb{0, 0, 0};
  double error = 0;  // mean reprojection error, pixels (COLMAP's ERROR; -1 when unknown)
};

struct ColmapModel {
  std::vector<ColmapImage> images;
  std::vector<ColmapPoint> points;
};

// Writes cameras.txt, images.txt and points3D.txt into `folder` (created when
// missing). Image i gets IMAGE_ID and CAMERA_ID i + 1; its camera is OPENCV
// (fx fy cx cy k1 k2 p1 p2) when k3 == 0, else FULL_OPENCV with k4 = k5 =
// k6 = 0. Numbers are written with 17 significant digits (doubles round-trip,
// also through COLMAP's long double parsing); the bytes depend only on the
// model. Every file is written to a temporary name and all three are renamed
// into place only once all are complete.
// Throws InputError, before writing anything, when the model cannot be
// written: naming the image for a camera with skew (COLMAP has no skew
// parameter) or an invalid camera, a pose that is not a rigid transform, a
// name that is empty, repeated or contains whitespace, a non-finite pixel or
// an unknown point_id; naming the point for a repeated or negative id or a
// non-finite position or error.
void WriteColmapTextModel(const std::string& folder, const ColmapModel& model);

// Reads the text model in `folder` as COLMAP or WriteColmapTextModel wrote it:
// comment and blank lines skipped, empty POINTS2D lines, cameras shared by
// several images, ids in any order, tracks of any length. Images are returned
// in increasing IMAGE_ID, points in increasing POINT3D_ID; observations keep
// their POINT2D_IDX order. Camera models: SIMPLE_PINHOLE, PINHOLE,
// SIMPLE_RADIAL, RADIAL, OPENCV, and FULL_OPENCV with k4 = k5 = k6 = 0.
// Throws InputError "<file>: line N: <problem>" on malformed content (wrong
// field counts, bad numbers, unknown camera models or ids, tracks that do
// not match the images' POINTS2D), and "<file>: cannot open for reading" when
// a file is missing.
ColmapModel ReadColmapTextModel(const std::string& folder);

}  // namespace polescan
