// Range bundles (format/range-bundle.md): what polescan-decode makes of one
// capture bundle. Per rangefinder and per pixel: the 3D point in the camera
// frame, the decoded projector coordinates, the white-black contrast, the
// sub-stripe fit's residual, a mask saying whether the pixel has a point and
// if not why, and the texture; with the rangefinder's models copied from the
// capture. Input of polescan-calibrate and polescan-fuse.
//
//   CaptureReader capture("captures/S001.h5");
//   RangeBundle range = MakeRangeBundleHeader(capture.metadata(), "captures/S001.h5",
//                                             Sha256OfFile("captures/S001.h5"), "polescan-decode 0.4.0", provenance);
//   for (RangeImage& image : range.rangefinders) {
//     // fill image.xyz_mm, projector_px, contrast, residual_px, mask, texture (already sized)
//     image.UpdateCounts();
//   }
//   WriteRangeBundle("work/S001/range.h5", range);   // only now does the file exist
//
//   const RangeBundle r = ReadRangeBundle("work/S001/range.h5");  // read-only, validated
//   const RangeImage& a1 = r.rangefinders[r.FindRangefinder("A1")];
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "polescan/bundle/capture_bundle.h"
#include "polescan/bundle/range_mask.h"
#include "polescan/geometry/camera_model.h"
#include "polescan/geometry/rigid3.h"
#include "polescan/rig/sequence.h"
#include "polescan/util/image.h"
#include "polescan/util/provenance.h"

namespace polescan {

constexpr const char* kRangeFormatName = "polescan-range";
constexpr const char* kRangeFormatVersion = "1.2.0";
constexpr int kRangeFormatMajor = 1;

// How many pixels have each mask bit. A pixel may have several reasons, so
// the reasons may add up to more than the invalid pixels.
struct RangeMaskCounts {
  std::int64_t valid = 0;
  std::int64_t low_contrast = 0;
  std::int64_t saturated = 0;
  std::int64_t impossible_code = 0;
  std::int64_t unreliable_bit = 0;
  std::int64_t inconsistent = 0;
  std::int64_t interfered = 0;

  static RangeMaskCounts Of(const std::vector<std::uint8_t>& mask);
  bool operator==(const RangeMaskCounts& o) const;
  bool operator!=(const RangeMaskCounts& o) const { return !(*this == o); }
};

// One rangefinder's range image. Pixel arrays are row-major, [row][column],
// width x height pixels; pixel (column u, row v) has its centre at (u, v).
struct RangeImage {
  std::string id;
  std::string pole;
  int time_slot = 0;
  int width = 0, height = 0;  // pixels; equal to camera.width and camera.height
  CameraModel camera;
  ProjectorModel projector;
  Rigid3d camera_from_projector;
  Rigid3d nominal_world_from_camera;  // from the rig description; calibration refines it
  std::vector<PatternAxis> coded_axes;  // the sequence's axes in its order: projector_px[a] is coded_axes[a]
  int bit_depth = 8;                    // the capture's significant bits per sample (texture: uint8 when <= 8)
  int texture_channels = 3;             // 1 (grey) or 3 (RGB)

  std::vector<float> xyz_mm;                     // [row][column][3] point in the camera frame, mm; NaN unless valid
  std::vector<std::vector<float>> projector_px;  // [axis][row][column] projector pixel (pixel-centre convention); NaN unless valid
  std::vector<float> contrast;                   // [row][column] (white - black) / full scale, in [-1, 1]
  std::vector<float> residual_px;                // [row][column] sub-stripe fit RMS residual, projector px; NaN: not computed
  std::vector<std::uint8_t> mask;                // [row][column] RangeMask bits
  // From format 1.1 (empty when a 1.0 file is read): [row][column]
  // RangeEstimate (kNone unless valid) and RangeReason.
  std::vector<std::uint8_t> estimate;
  std::vector<std::uint8_t> reason;
  ImageU16 texture;                              // the capture's texture, uint8 samples widened (bit_depth says which)
  // Pixels per mask bit: filled by the reader; writers call UpdateCounts().
  // WriteRangeBundle refuses counts that disagree with the mask.
  RangeMaskCounts counts;

  std::size_t num_pixels() const { return std::size_t(width) * std::size_t(height); }
  // Sizes every pixel array for width x height and coded_axes: xyz_mm,
  // projector_px and residual_px NaN, contrast 0, mask 0 (no pixel decided
  // yet: the writer refuses a 0), estimate and reason 0, texture 0.
  void AllocatePixels();
  // Whether pixel i has a sub-stripe point (a fine, wide or noise fit; any
  // valid point of a format 1.0 file, which has no estimate map): what
  // calibration measures with.
  bool IsSubStripe(std::size_t i) const {
    if (mask[i] != kRangeValid) return false;
    if (estimate.empty()) return true;
    return estimate[i] >= std::uint8_t(RangeEstimate::kFineFit) && estimate[i] <= std::uint8_t(RangeEstimate::kNoiseFit);
  }
  // Takes pixel i's point away for `reason`: mask, reason and estimate,
  // xyz_mm, projector_px and residual_px NaN (counts: UpdateCounts).
  void MaskPixel(std::size_t i, RangeReason reason);
  void UpdateCounts() { counts = RangeMaskCounts::Of(mask); }
  // Index of an axis in coded_axes (and projector_px), -1 when not coded.
  int AxisIndex(PatternAxis axis) const;
  // The largest sample value, 2^bit_depth - 1: contrast is a fraction of it.
  int full_scale() const { return (1 << bit_depth) - 1; }
};

// Pixels per reason and per estimate (format 1.1's `reason` and `estimate`),
// over the whole image and per region of a 3 x 3 grid over it (region r =
// 3 * row + column of the grid, kRegionNames).
struct RangeReasonTable {
  static constexpr int kRegions = 9;
  static constexpr const char* kRegionNames[kRegions] = {"top left",    "top",    "top right",
                                                         "left",        "centre", "right",
                                                         "bottom left", "bottom", "bottom right"};
  std::int64_t pixels = 0;
  std::int64_t reason[kRangeReasonCount] = {};      // invalid pixels only: why they have no point
  std::int64_t fell_back[kRangeReasonCount] = {};   // valid pixels: why their estimate is not the first
  std::int64_t estimate[kRangeEstimateCount] = {};  // valid pixels per estimate ([0]: invalid pixels)
  std::int64_t region_pixels[kRegions] = {};
  std::int64_t region_valid[kRegions] = {};
  std::int64_t region_reason[kRegions][kRangeReasonCount] = {};  // invalid pixels per region and reason
  // Empty when the image has no reason map (a format 1.0 file).
  static RangeReasonTable Of(const RangeImage& image);
  void Add(const RangeReasonTable& other);
  static int RegionOf(int x, int y, int width, int height);
};

struct RangeBundle {
  std::string format_version = kRangeFormatVersion;  // as read; writers always write the current one
  std::string created_utc;   // the source capture's, never the clock (reproducible bytes)
  std::string writer;        // tool and version that wrote the file, "polescan-decode 0.4.0 (abc123)"
  std::string subject_id;
  std::string session_id;
  std::string rig_id;
  CaptureKind kind = CaptureKind::kSubject;
  std::string source_capture;         // the capture bundle's file name, as given
  std::string source_capture_sha256;  // 64 lowercase hex digits of the whole capture file
  std::vector<RangeImage> rangefinders;  // in the capture's order
  Provenance provenance;

  int FindRangefinder(const std::string& id) const;  // index or -1
};

// A range bundle for `capture` with every header field and each
// rangefinder's ids, models and coded axes copied from it, and pixel arrays
// allocated (RangeImage::AllocatePixels): a decoder fills only pixel data.
RangeBundle MakeRangeBundleHeader(const CaptureMetadata& capture, const std::string& capture_path,
                                  const std::string& capture_sha256, const std::string& writer,
                                  const Provenance& provenance);

struct RangeWriterOptions {
  // Deflate level 0..9 for every pixel dataset (0 = no deflate). Level 1 is
  // several times faster than 6 for a few percent in size.
  int deflate_level = 1;
  // Rows per chunk (whole rows; clamped to the image height).
  int chunk_rows = 64;
  bool Check(std::string* why) const;
};

// Writes atomically (a temporary beside `path`, renamed when complete), the
// same bundle always giving the same bytes. Checks the whole bundle first
// and writes nothing when it breaks the format: InternalError
// "<path>: <hdf5 path>: <problem>" naming the first violation (the caller
// built an inconsistent bundle), InputError for bad options.
void WriteRangeBundle(const std::string& path, const RangeBundle& bundle, const RangeWriterOptions& options = {});

struct RangeReadOptions {
  // Read the pixel datasets. Off: header, models and counts only (fast; the
  // pixel vectors stay empty and pixel invariants are not checked).
  bool pixels = true;
  // Without pixels: still read mask, estimate and reason (what a summary
  // per reason and region needs).
  bool maps = false;
};

// Opens read-only and checks every rule of format 1.x (accepting unknown
// extras); throws InputError "<file>: <hdf5 path>: <problem>" on the first
// violation: not HDF5 or truncated, another format_name, major version != 1,
// missing dataset, wrong dtype or shape, xyz finite where the mask says
// invalid, counts that disagree with the mask, a chunk failing its checksum, ...
RangeBundle ReadRangeBundle(const std::string& path, const RangeReadOptions& options = {});

// Every violation of format 1.x in the file (empty when valid), reading every
// chunk (so every Fletcher32 checksum). Never throws for a bad file; a file
// that is not HDF5 or is truncated is one violation at "/".
std::vector<Violation> ValidateRangeBundle(const std::string& path);

// The root attribute format_name of an HDF5 file ("polescan-capture",
// "polescan-range", ...), "" when the file is not HDF5 or has none.
std::string ReadFormatName(const std::string& path);

}  // namespace polescan
