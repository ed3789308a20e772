// polescan-import: a real structured-light capture (one camera, one
// projector: a folder of images, a sequence description, an OpenCV procam
// calibration) as a capture bundle with one pole and one rangefinder
// (format/import.md, format/capture-bundle.md).
//
//   ImportOptions options;
//   options.image_dir = "capture_0";
//   options.sequence_path = "opencv-1024x768.json";
//   options.calibration_path = "calibration_result.xml";
//   options.out_path = "captures/board0.h5";
//   ImportSummary summary = RunImport(options);   // the bundle exists only if this returns
//
// The images are opened read-only and never modified. The same inputs and
// options give the same bytes at any thread count: nothing in the bundle comes
// from the clock or the files' dates (created_utc is an option).
#pragma once

#include <cstdint>
#include <string>

#include "polescan/bundle/capture_bundle.h"
#include "polescan/geometry/rigid3.h"
#include "polescan/import/image_folder.h"
#include "polescan/import/import_sequence.h"
#include "polescan/import/procam_calibration.h"
#include "polescan/rig/rig.h"
#include "polescan/util/provenance.h"

namespace polescan {

// created_utc when none is given: the capture time is unknown. A fixed value,
// not the clock or a file date, so that re-imports give identical bytes.
constexpr const char* kUnknownCaptureTime = "1970-01-01T00:00:00Z";

struct ImportOptions {
  // ---- inputs and output (all required) ----
  std::string image_dir;         // folder of the captured images
  std::string sequence_path;     // the sequence description (JSON, format/import.md)
  std::string calibration_path;  // camera + projector calibration (OpenCV FileStorage XML/YAML/JSON)
  std::string out_path;          // the capture bundle to write; its folder must exist
  // Shell pattern (fnmatch: *, ?, [...]) choosing the image files of the folder,
  // taken in natural order (graycode_2 before graycode_10). "" (default): every
  // file with an image extension. Not allowed when the sequence lists its images.
  std::string pattern;

  // ---- identity, recorded in the bundle ----
  std::string subject_id;                  // default "": the output file's name without extension
  std::string session_id = "session-1";    // the capture session
  std::string rig_id = "import";           // the rig's name (there is no rig description)
  std::string created_utc = kUnknownCaptureTime;  // capture time, ISO 8601 UTC; default: unknown (1970-01-01)
  CaptureKind kind = CaptureKind::kSubject;       // subject, or calibration-target
  std::string pole_id = "P1";              // the one pole, standing at the world origin facing +X
  std::string rangefinder_id = "P1-1";     // the one rangefinder (no '/')
  Rigid3d nominal_world_from_camera;       // default identity: the world frame is the camera frame

  // ---- timing (the images carry none) ----
  double frame_period_s = Timing().frame_period_s;  // s from one frame to the next (default 0.5/22, as rigs)
  double exposure_s = Timing().exposure_s;          // s per frame, <= frame_period_s (default 0.02)

  // ---- pixels ----
  ColorToGrey color = ColorToGrey::kLuma;  // colour images: Rec. 601 luma (default) or refused
  // Significant bits per sample: 0 (default) from the files (8 for 8-bit
  // images; for 16-bit ones the file's BitsPerSample when 9..15, else 16);
  // else 8 for 8-bit images or 9..16 for 16-bit ones. Samples above 2^bits - 1 are an error.
  int bit_depth = 0;
  // The texture: "" (default) the white frame (in colour when the images are
  // colour); without a white frame, the per-pixel maximum of the first plain
  // and inverse code pair. All digits: that frame number (0-based). Anything
  // else: an image file (path as given) of the frames' size and sample size.
  std::string texture;

  ProcamCalibrationOptions calibration;  // key names, translation unit, R, T direction
  CaptureWriterOptions writer;           // deflate level, shuffle
  bool Check(std::string* why) const;
};

struct ImportSummary {
  std::string out_path;
  int num_frames = 0;
  int width = 0, height = 0;
  int bit_depth = 0;
  int source_channels = 1;        // channels of the first image file (3 or 4: converted to grey)
  std::string image_format;       // OpenImageIO's name of the first file's format, "png"
  std::string first_image, last_image;  // file names of frames 0 and n-1
  std::string sequence_kind;      // "preset opencv-graycode", or the general form's summary
  int projector_width = 0, projector_height = 0;
  std::string coded_axes;         // "u", "v" or "uv"
  std::string texture_source;     // "frame 40 (white)", "file X", "max of frames 0 and 1"
  int texture_channels = 1;
  std::string rotation_key;       // the calibration key R was read from
  double baseline_mm = 0;         // |camera_from_projector translation|
  bool created_utc_given = false;
  std::string created_utc;
  std::uint64_t bundle_bytes = 0;
  StackStorage storage;
  double read_seconds = 0;        // reading images and writing the stack
  double total_seconds = 0;
  Provenance provenance;          // as recorded in the bundle
  std::string BriefReport() const;
};

// Reads everything, checks everything (errors are InputError naming the file
// and field), then writes the bundle atomically: on any failure nothing is
// left at out_path.
ImportSummary RunImport(const ImportOptions& options);

}  // namespace polescan
