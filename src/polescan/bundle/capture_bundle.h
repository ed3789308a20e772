// Capture bundles (format/capture-bundle.md): the raw pattern stacks of every
// rangefinder of one capture, with the rig and sequence metadata needed to
// decode them. Written once by acquisition or import, never modified.
//
//   CaptureMetadata metadata = MakeCaptureMetadata(rig, header);
//   CaptureWriter writer("captures/S001.h5", metadata);
//   for each rangefinder r, frame f: writer.WriteFrame(r, f, image);
//   for each rangefinder r: writer.WriteTexture(r, texture);
//   writer.Commit();                      // only now does captures/S001.h5 exist
//
//   CaptureReader reader("captures/S001.h5");   // read-only, metadata validated
//   ImageU16 frame = reader.ReadFrame<std::uint16_t>(0, 5);
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "polescan/geometry/camera_model.h"
#include "polescan/geometry/rigid3.h"
#include "polescan/rig/rig.h"
#include "polescan/rig/sequence.h"
#include "polescan/util/image.h"
#include "polescan/util/provenance.h"

namespace polescan {

constexpr const char* kCaptureFormatName = "polescan-capture";
constexpr const char* kCaptureFormatVersion = "1.1.0";
constexpr int kCaptureFormatMajor = 1;

// Limits a reader enforces so that a corrupt or hostile file cannot make it
// allocate without bound.
constexpr int kMaxImageSide = 16384;   // pixels, camera width or height
constexpr int kMaxFrames = 1024;       // frames per pattern stack
constexpr int kMaxRangefinders = 256;  // rangefinders per bundle

enum class CaptureKind { kSubject, kCalibrationTarget };
std::string ToString(CaptureKind kind);  // "subject", "calibration-target"

enum class PixelType { kUint8, kUint16 };
std::string ToString(PixelType type);  // "uint8", "uint16"

struct CaptureHeader {
  std::string format_version = kCaptureFormatVersion;  // as stored; writers always write the current one
  std::string created_utc;  // ISO 8601 UTC, "2026-12-14T18:00:00Z"
  std::string writer;       // tool and version that wrote the bundle
  std::string subject_id;
  std::string session_id;
  std::string rig_id;
  CaptureKind kind = CaptureKind::kSubject;
};

struct RangefinderCapture {
  std::string id;
  std::string pole;
  int time_slot = 0;
  CameraModel camera;
  int bit_depth = 8;             // significant bits per sample (8 for uint8; 9..16 for uint16)
  ProjectorModel projector;
  Rigid3d camera_from_projector;
  Rigid3d nominal_world_from_camera;
  PatternSequence sequence;
  std::vector<double> timestamps_s;  // per frame, seconds from capture start (mid-exposure)
  std::vector<double> exposure_s;    // per frame, seconds
  int texture_channels = 3;          // 1 (grey) or 3 (RGB)

  PixelType pixel_type() const { return bit_depth <= 8 ? PixelType::kUint8 : PixelType::kUint16; }
  int num_frames() const { return sequence.num_frames(); }
};

struct CaptureMetadata {
  CaptureHeader header;
  std::string rig_description_json;  // the rig description the capture used (canonical JSON)
  int num_time_slots = 1;
  std::vector<Pole> poles;
  std::vector<RangefinderCapture> rangefinders;
  Provenance provenance;

  int FindRangefinder(const std::string& id) const;  // index or -1
};

// Metadata for a capture through `rig`: every rangefinder with its nominal
// pose, the rig's sequence, and frame times from the rig's timing and slots.
CaptureMetadata MakeCaptureMetadata(const Rig& rig, const CaptureHeader& header, const Provenance& provenance,
                                    int texture_channels = 3);

// ---------------------------------------------------------------------------

struct CaptureWriterOptions {
  // Deflate level 0..9 for the pattern stacks and textures (0 = no deflate).
  // Level 1 is about 3x faster than 6 on binary stripe images for ~10% size.
  int deflate_level = 1;
  // Byte shuffle before deflate (only matters for uint16 stacks).
  bool shuffle = true;
  bool Check(std::string* why) const;
};

class CaptureWriter {
 public:
  // Creates a temporary file beside `path` with all metadata and empty stacks.
  // Throws InputError when the metadata is not valid for format v1.
  CaptureWriter(const std::string& path, const CaptureMetadata& metadata, const CaptureWriterOptions& options = {});
  ~CaptureWriter();  // without Commit(): removes the temporary file
  CaptureWriter(const CaptureWriter&) = delete;
  CaptureWriter& operator=(const CaptureWriter&) = delete;

  // Writes one frame (width x height, 1 channel) of one rangefinder's stack.
  // 8-bit images are accepted for uint16 stacks only when bit_depth is 8.
  void WriteFrame(int rangefinder, int frame, const ImageU8& image);
  void WriteFrame(int rangefinder, int frame, const ImageU16& image);
  void WriteTexture(int rangefinder, const ImageU8& image);
  void WriteTexture(int rangefinder, const ImageU16& image);
  // Checks that every frame and texture was written, closes the file and
  // renames it into place. Throws (and leaves nothing) when something is missing.
  void Commit();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// ---------------------------------------------------------------------------

// One problem found in a bundle: the HDF5 path and what is wrong there.
struct Violation {
  std::string path;     // "/rangefinders/A1/frames"
  std::string message;  // "dtype float32, expected uint8 or uint16"
  std::string ToString() const { return path + ": " + message; }
};

struct ValidationOptions {
  // Also read every chunk of every stack and texture, verifying its Fletcher32
  // checksum (slow: reads the whole file). Off: metadata, types and shapes only.
  bool read_all_data = true;
};

// Every violation of format v1 in the file (empty when valid). Never throws
// for a bad file; a file that is not HDF5 or is truncated is one violation at "/".
std::vector<Violation> ValidateCaptureBundle(const std::string& path, const ValidationOptions& options = {});

// Storage statistics for summaries.
struct StackStorage {
  std::uint64_t logical_bytes = 0;  // frames x rows x columns x sample size
  std::uint64_t stored_bytes = 0;   // bytes on disk after compression
};

class CaptureReader {
 public:
  // Opens read-only and reads and validates all metadata; throws InputError
  // "<file>: <hdf5 path>: <problem>" on the first violation.
  explicit CaptureReader(const std::string& path);
  ~CaptureReader();
  CaptureReader(const CaptureReader&) = delete;
  CaptureReader& operator=(const CaptureReader&) = delete;

  const std::string& path() const;
  const CaptureMetadata& metadata() const;
  int num_rangefinders() const { return int(metadata().rangefinders.size()); }
  const RangefinderCapture& rangefinder(int index) const { return metadata().rangefinders.at(index); }

  // One frame. T = uint16_t reads any stack; T = uint8_t only uint8 stacks.
  // A chunk failing its checksum is an InputError naming the frame.
  template <typename T>
  Image<T> ReadFrame(int rangefinder, int frame) const;
  // The whole stack, [frame][row][column] contiguous (frames x height x width).
  template <typename T>
  std::vector<T> ReadStack(int rangefinder) const;
  template <typename T>
  Image<T> ReadTexture(int rangefinder) const;
  StackStorage stack_storage(int rangefinder) const;
  std::uint64_t file_size() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace polescan
