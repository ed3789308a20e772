// Internal to the bundle module: the HDF5 layout that capture bundles
// (format/capture-bundle.md) and range bundles (format/range-bundle.md) share,
// written and parsed by one piece of code each:
//   - reproducible files (superblock v2, no object timestamps);
//   - a rangefinder's camera and projector groups, its nominal pose, 4 x 4
//     row-major transforms;
//   - chunked pixel datasets with built-in filters and Fletcher32 (the
//     filters themselves, run outside HDF5: chunk_filters.h);
//   - the /provenance group;
//   - a parser that reports every problem to a ViolationSink as
//     "<hdf5 path>: <problem>" (the reader's sink throws on the first, the
//     validator's collects them all).
#pragma once

#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "polescan/bundle/internal/h5.h"
#include "polescan/bundle/internal/metadata_check.h"
#include "polescan/geometry/camera_model.h"
#include "polescan/geometry/rigid3.h"
#include "polescan/util/provenance.h"

namespace polescan::layout {

// "/a" + "b" -> "/a/b"; "/" + "b" -> "/b".
std::string Join(const std::string& parent, const std::string& name);
// "[3, 4]".
std::string DimsText(const std::vector<hsize_t>& dims);

// ---- writing ---------------------------------------------------------------

// Creates `path` (which must not exist) so that the same contents always give
// the same bytes: superblock v2 and v2 object headers (HDF5 >= 1.8, metadata
// checksums), and no modification times on any object, the root included.
h5::Id CreateReproducibleFile(const std::string& path);

// A transform as a 4 x 4 float64 dataset, row-major: element [i][j] is row i, column j.
void WriteTransform(hid_t parent, const std::string& name, const Rigid3d& transform);

// <rangefinder>/camera: @model @bit_depth @width @height, K [3, 3], distortion [5].
void WriteCameraGroup(hid_t rangefinder, const CameraModel& camera, int bit_depth);
// <rangefinder>/projector: @kind @coded_axes @model @width @height, K, distortion,
// camera_from_projector [4, 4].
void WriteProjectorGroup(hid_t rangefinder, const ProjectorModel& projector, const Rigid3d& camera_from_projector);

// /provenance: @tool @version @git_revision @options_json @inputs_json.
void WriteProvenanceGroup(hid_t root, const Provenance& provenance);

// A chunked dataset with the format's filters: byte shuffle (when `shuffle`),
// deflate (level 1..9; 0 leaves it out), then Fletcher32 over the stored bytes.
h5::Id CreateChunkedDataset(hid_t parent, const std::string& name, hid_t file_type, const std::vector<hsize_t>& dims,
                            const std::vector<hsize_t>& chunk, bool shuffle, int deflate_level);

// ---- reading ---------------------------------------------------------------

// Opens `path` read-only; a missing, non-HDF5 or truncated file is one
// violation at "/" (and an invalid id).
h5::Id OpenReadOnly(const std::string& path, ViolationSink& sink);

// The parsing primitives both bundle readers use. Every method reports what
// is wrong to the sink and returns std::nullopt (or false) for that field.
class Parser {
 public:
  Parser(hid_t file, ViolationSink& sink) : file_(file), sink_(sink) {}

  void Fail(const std::string& path, const std::string& message) { sink_.Fail(path, message); }
  bool ok() const { return sink_.ok(); }
  hid_t file() const { return file_; }
  ViolationSink& sink() { return sink_; }

  // Root format_name equal to `name` and format_version "MAJOR.MINOR.PATCH"
  // with MAJOR == `major`; returns the version, or nullopt when the file must
  // not be read further (another format or major version).
  std::optional<std::string> FormatIdentity(const char* name, int major);
  // Every link in the file must be a hard link (no soft, external or user links).
  void CheckLinks();

  std::optional<h5::Id> OpenGroup(hid_t parent, const std::string& parent_path, const std::string& name);
  // A dataset whose data is inside this file (no virtual or external storage).
  std::optional<h5::Id> OpenDataset(hid_t parent, const std::string& parent_path, const std::string& name);

  std::optional<std::string> String(hid_t object, const std::string& path, const std::string& name);
  std::optional<std::vector<std::string>> Strings(hid_t object, const std::string& path, const std::string& name);
  std::optional<std::int64_t> Integer(hid_t object, const std::string& path, const std::string& name, std::int64_t lo,
                                      std::int64_t hi);
  std::optional<std::vector<double>> Floats(hid_t object, const std::string& path, const std::string& name,
                                            std::size_t count);
  // A float64 dataset of exactly this shape.
  std::optional<std::vector<double>> FloatDataset(hid_t parent, const std::string& parent_path,
                                                  const std::string& name, const std::vector<hsize_t>& dims);
  std::optional<Rigid3d> Transform(hid_t parent, const std::string& parent_path, const std::string& name);
  // @width @height, K, distortion of a camera or projector group.
  std::optional<CameraModel> Lens(hid_t group, const std::string& path, int max_side);

  // <rangefinder>/camera as WriteCameraGroup writes it; false when the lens is
  // incomplete (its size unknown), so that pixel shapes cannot be checked.
  bool CameraGroup(hid_t rangefinder, const std::string& path, CameraModel* camera, int* bit_depth);
  // <rangefinder>/projector as WriteProjectorGroup writes it.
  void ProjectorGroup(hid_t rangefinder, const std::string& path, ProjectorModel* projector,
                      Rigid3d* camera_from_projector);

  // /rangefinders@ids, checked against the child groups: every child listed,
  // every listed id present, at most `max` ids. Returns the ids present, in order.
  std::vector<std::string> RangefinderIds(hid_t rangefinders, std::size_t max);

  // Chunked with exactly `expected_chunk`, only deflate, shuffle and
  // Fletcher32, and Fletcher32 present. `chunk_rule` names the rule in the
  // message for an unchunked dataset ("one chunk per frame").
  void CheckStorage(hid_t dataset, const std::string& path, const std::vector<hsize_t>& expected_chunk,
                    const std::string& chunk_rule);

  // /provenance; the group is required, tool and version too.
  void ProvenanceGroup(Provenance* provenance);

 private:
  hid_t file_;
  ViolationSink& sink_;
  std::set<std::string> bad_links_;
};

}  // namespace polescan::layout
