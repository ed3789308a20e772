// Reading and validating capture bundles. One parser serves both: the reader
// stops at the first violation (strict sink), the validator collects them all.
#include <cmath>
#include <filesystem>
#include <set>

#include "polescan/bundle/capture_bundle.h"
#include "polescan/bundle/internal/chunk_filters.h"
#include "polescan/bundle/internal/h5.h"
#include "polescan/bundle/internal/metadata_check.h"
#include "polescan/bundle/internal/shared_layout.h"
#include "polescan/util/json.h"

namespace polescan {
namespace {

using layout::DimsText;
using layout::Join;

// Parses one file into CaptureMetadata, reporting every problem to the sink.
class CaptureParser : public layout::Parser {
 public:
  using layout::Parser::Parser;

  // Returns false when the file is too broken to go on (wrong format or major version).
  bool Parse(CaptureMetadata* m, std::vector<h5::Id>* frames, std::vector<h5::Id>* textures);

 private:
  std::optional<PatternSequence> Sequence(hid_t parent, const std::string& parent_path, int* num_frames);
};

std::optional<PatternSequence> CaptureParser::Sequence(hid_t parent, const std::string& parent_path, int* num_frames) {
  auto group = OpenGroup(parent, parent_path, "sequence");
  if (!group) return std::nullopt;
  const std::string path = Join(parent_path, "sequence");
  // Per-frame columns; all must have the same length.
  std::optional<std::size_t> length;
  bool ok = true;
  auto column = [&](const std::string& name, H5T_class_t type_class) -> std::optional<h5::Id> {
    auto dataset = OpenDataset(group->get(), path, name);
    if (!dataset) {
      ok = false;
      return std::nullopt;
    }
    const h5::DatasetInfo info = h5::DescribeDataset(dataset->get());
    if (info.type_class != type_class) {
      Fail(Join(path, name), "dtype " + info.TypeName() + ", expected " +
                                 (type_class == H5T_STRING ? "string" : type_class == H5T_FLOAT ? "float64" : "integer"));
      ok = false;
      return std::nullopt;
    }
    if (info.dims.size() != 1) {
      Fail(Join(path, name), "shape " + DimsText(info.dims) + ", expected [frame]");
      ok = false;
      return std::nullopt;
    }
    if (length && *length != info.dims[0]) {
      Fail(Join(path, name), "length " + std::to_string(info.dims[0]) + " differs from the other sequence columns (" +
                                 std::to_string(*length) + ")");
      ok = false;
      return std::nullopt;
    }
    length = info.dims[0];
    if (info.dims[0] > hsize_t(kMaxFrames)) {
      Fail(Join(path, name), std::to_string(info.dims[0]) + " frames, more than the limit of " +
                                 std::to_string(kMaxFrames));
      ok = false;
      return std::nullopt;
    }
    return dataset;
  };
  auto role = column("role", H5T_STRING);
  auto axis = column("axis", H5T_STRING);
  auto bit = column("bit", H5T_INTEGER);
  auto inverse = column("inverse", H5T_INTEGER);
  auto phase = column("phase_rad", H5T_FLOAT);
  auto period = column("period_px", H5T_FLOAT);
  auto name = column("name", H5T_STRING);
  auto axes_group = OpenGroup(group->get(), path, "axes");
  if (!ok || !axes_group) return std::nullopt;

  PatternSequence sequence;
  const std::vector<std::string> roles = h5::ReadAllStrings(role->get());
  const std::vector<std::string> axes = h5::ReadAllStrings(axis->get());
  const std::vector<std::int64_t> bits = h5::ReadAllInt64(bit->get());
  const std::vector<std::int64_t> inverses = h5::ReadAllInt64(inverse->get());
  const std::vector<double> phases = h5::ReadAllFloat64(phase->get());
  const std::vector<double> periods = h5::ReadAllFloat64(period->get());
  const std::vector<std::string> names = h5::ReadAllStrings(name->get());
  for (std::size_t f = 0; f < roles.size(); ++f) {
    FrameSpec spec;
    if (!FrameRoleFromString(roles[f], &spec.role)) {
      Fail(Join(path, "role"), "frame " + std::to_string(f) + ": unknown role \"" + roles[f] +
                                   "\" (white, black, gray_code, binary_code, phase_shift, other)");
      return std::nullopt;
    }
    if (!PatternAxisFromString(axes[f], &spec.axis)) {
      Fail(Join(path, "axis"), "frame " + std::to_string(f) + ": unknown axis \"" + axes[f] + "\" (u, v or empty)");
      return std::nullopt;
    }
    if (inverses[f] != 0 && inverses[f] != 1) {
      Fail(Join(path, "inverse"), "frame " + std::to_string(f) + ": must be 0 or 1");
      return std::nullopt;
    }
    spec.bit = int(std::clamp<std::int64_t>(bits[f], -1, 1 << 20));
    spec.inverse = inverses[f] == 1;
    spec.phase_rad = phases[f];
    spec.period_px = periods[f];
    spec.name = names[f];
    sequence.frames.push_back(spec);
  }
  const std::string axes_path = Join(path, "axes");
  for (const std::string& axis_name : h5::ChildNames(axes_group->get())) {
    const std::string axis_path = Join(axes_path, axis_name);
    AxisCoding coding;
    if (axis_name != "u" && axis_name != "v") {
      Fail(axis_path, "an axis group must be named u or v");
      return std::nullopt;
    }
    PatternAxisFromString(axis_name, &coding.axis);
    auto axis_group = OpenGroup(axes_group->get(), axes_path, axis_name);
    if (!axis_group) return std::nullopt;
    auto code_bits = Integer(axis_group->get(), axis_path, "code_bits", 1, 16);
    auto width = Floats(axis_group->get(), axis_path, "stripe_width_px", 1);
    auto offset = Floats(axis_group->get(), axis_path, "offset_px", 1);
    if (!code_bits || !width || !offset) return std::nullopt;
    coding.code_bits = int(*code_bits);
    coding.stripe_width_px = width->front();
    coding.offset_px = offset->front();
    sequence.axes.push_back(coding);
  }
  *num_frames = int(sequence.frames.size());
  return sequence;
}

bool CaptureParser::Parse(CaptureMetadata* m, std::vector<h5::Id>* frames, std::vector<h5::Id>* textures) {
  const hid_t root = file();
  auto version = FormatIdentity(kCaptureFormatName, kCaptureFormatMajor);
  if (!version) return false;
  m->header.format_version = *version;
  CheckLinks();

  auto text = [&](const std::string& name, std::string* out) {
    if (auto v = String(root, "/", name)) *out = *v;
  };
  text("created_utc", &m->header.created_utc);
  text("writer", &m->header.writer);
  text("subject_id", &m->header.subject_id);
  text("session_id", &m->header.session_id);
  text("rig_id", &m->header.rig_id);
  if (auto kind = String(root, "/", "kind")) {
    if (*kind == "subject") m->header.kind = CaptureKind::kSubject;
    else if (*kind == "calibration-target") m->header.kind = CaptureKind::kCalibrationTarget;
    else Fail("/", "kind \"" + *kind + "\", expected \"subject\" or \"calibration-target\"");
  }

  // /rig
  if (auto rig = OpenGroup(root, "/", "rig")) {
    if (auto id = String(rig->get(), kRigGroup, "rig_id")) {
      if (*id != m->header.rig_id) Fail(kRigGroup, "rig_id \"" + *id + "\" differs from the root's \"" + m->header.rig_id + "\"");
    }
    if (auto slots = Integer(rig->get(), kRigGroup, "num_time_slots", 1, 256)) m->num_time_slots = int(*slots);
    if (auto json = String(rig->get(), kRigGroup, "description_json")) m->rig_description_json = *json;
    if (auto poles = OpenGroup(rig->get(), kRigGroup, "poles")) {
      for (const std::string& id : h5::ChildNames(poles->get())) {
        const std::string path = Join(kPolesGroup, id);
        auto pole_group = OpenGroup(poles->get(), kPolesGroup, id);
        if (!pole_group) continue;
        Pole p;
        p.id = id;
        auto position = Floats(pole_group->get(), path, "position_mm", 2);
        auto heading = Floats(pole_group->get(), path, "heading_rad", 1);
        auto width = Floats(pole_group->get(), path, "width_mm", 1);
        auto depth = Floats(pole_group->get(), path, "depth_mm", 1);
        auto height = Floats(pole_group->get(), path, "height_mm", 1);
        if (!position || !heading || !width || !depth || !height) continue;
        p.position_mm = Eigen::Vector2d((*position)[0], (*position)[1]);
        p.heading_rad = heading->front();
        p.width_mm = width->front();
        p.depth_mm = depth->front();
        p.height_mm = height->front();
        m->poles.push_back(p);
      }
    }
  }

  // /rangefinders
  if (auto group = OpenGroup(root, "/", "rangefinders")) {
    for (const std::string& id : RangefinderIds(group->get(), std::size_t(kMaxRangefinders))) {
      const std::string path = Join(kRangefindersGroup, id);
      auto rf_group = OpenGroup(group->get(), kRangefindersGroup, id);
      if (!rf_group) continue;
      const hid_t g = rf_group->get();
      RangefinderCapture rf;
      rf.id = id;
      if (auto pole = String(g, path, "pole")) rf.pole = *pole;
      if (auto slot = Integer(g, path, "time_slot", 0, 255)) rf.time_slot = int(*slot);
      bool complete = CameraGroup(g, path, &rf.camera, &rf.bit_depth);
      ProjectorGroup(g, path, &rf.projector, &rf.camera_from_projector);
      if (auto t = Transform(g, path, "nominal_world_from_camera")) rf.nominal_world_from_camera = *t;
      int sequence_frames = -1;
      if (auto sequence = Sequence(g, path, &sequence_frames)) rf.sequence = *sequence;
      const std::vector<hsize_t> per_frame = {hsize_t(std::max(sequence_frames, 0))};
      if (sequence_frames >= 0) {
        if (auto t = OpenDataset(g, path, "timestamps_s")) {
          const h5::DatasetInfo info = h5::DescribeDataset(t->get());
          if (info.type_class != H5T_FLOAT || info.dims.size() != 1) Fail(Join(path, "timestamps_s"), "must be a 1-D float64 dataset");
          else rf.timestamps_s = h5::ReadAllFloat64(t->get());
        }
        if (auto e = OpenDataset(g, path, "exposure_s")) {
          const h5::DatasetInfo info = h5::DescribeDataset(e->get());
          if (info.type_class != H5T_FLOAT || info.dims.size() != 1) Fail(Join(path, "exposure_s"), "must be a 1-D float64 dataset");
          else rf.exposure_s = h5::ReadAllFloat64(e->get());
        }
      } else {
        complete = false;
      }
      // The pattern stack.
      const std::string frames_path = Join(path, "frames");
      h5::Id frames_dataset;
      if (auto d = OpenDataset(g, path, "frames")) {
        const h5::DatasetInfo info = h5::DescribeDataset(d->get());
        const bool integer = info.type_class == H5T_INTEGER && !info.is_signed;
        if (!integer || (info.type_size != 1 && info.type_size != 2)) {
          Fail(frames_path, "dtype " + info.TypeName() + ", expected uint8 or uint16");
        } else if (info.dims.size() != 3) {
          Fail(frames_path, "shape " + DimsText(info.dims) + ", expected [frame, row, column]");
        } else if (info.dims[0] > hsize_t(kMaxFrames)) {
          Fail(frames_path, std::to_string(info.dims[0]) + " frames, more than the limit of " + std::to_string(kMaxFrames));
        } else if (info.dims[1] > hsize_t(kMaxImageSide) || info.dims[2] > hsize_t(kMaxImageSide)) {
          Fail(frames_path, "shape " + DimsText(info.dims) + " exceeds the limit of " + std::to_string(kMaxImageSide) +
                                " pixels a side");
        } else if (complete && (info.dims[1] != hsize_t(rf.camera.height) || info.dims[2] != hsize_t(rf.camera.width))) {
          Fail(frames_path, "shape " + DimsText(info.dims) + " does not match the camera's " +
                                std::to_string(rf.camera.width) + " x " + std::to_string(rf.camera.height));
        } else if (complete && info.dims[0] != hsize_t(sequence_frames)) {
          Fail(frames_path, std::to_string(info.dims[0]) + " frames, but the sequence describes " +
                                std::to_string(sequence_frames));
        } else if ((info.type_size == 1) != (rf.bit_depth <= 8)) {
          Fail(frames_path, "dtype " + info.TypeName() + " does not fit camera bit_depth " + std::to_string(rf.bit_depth));
        } else {
          CheckStorage(d->get(), frames_path, {1, info.dims[1], info.dims[2]}, "one chunk per frame");
          frames_dataset = std::move(*d);
        }
      }
      const std::string texture_path = Join(path, "texture");
      h5::Id texture_dataset;
      if (auto d = OpenDataset(g, path, "texture")) {
        const h5::DatasetInfo info = h5::DescribeDataset(d->get());
        const std::size_t expected_size = rf.bit_depth <= 8 ? 1 : 2;
        if (info.type_class != H5T_INTEGER || info.is_signed || info.type_size != expected_size) {
          Fail(texture_path, "dtype " + info.TypeName() + ", expected " + (expected_size == 1 ? "uint8" : "uint16") +
                                 " like the stack");
        } else if (info.dims.size() != 3 || (info.dims[2] != 1 && info.dims[2] != 3) ||
                   (complete && (info.dims[0] != hsize_t(rf.camera.height) || info.dims[1] != hsize_t(rf.camera.width)))) {
          Fail(texture_path, "shape " + DimsText(info.dims) + ", expected [" + std::to_string(rf.camera.height) + ", " +
                                 std::to_string(rf.camera.width) + ", 1 or 3]");
        } else {
          rf.texture_channels = int(info.dims[2]);
          CheckStorage(d->get(), texture_path, info.dims, "one chunk per texture");
          texture_dataset = std::move(*d);
        }
      }
      frames->push_back(std::move(frames_dataset));
      textures->push_back(std::move(texture_dataset));
      m->rangefinders.push_back(std::move(rf));
    }
  }

  ProvenanceGroup(&m->provenance);

  if (ok()) CheckMetadataSemantics(*m, sink());
  return true;
}

// Reads one frame of a stack into `out` (T's native type).
template <typename T>
bool ReadFrameInto(hid_t dataset, int frame, int height, int width, T* out, std::string* problem) {
  h5::Id file_space(H5Dget_space(dataset));
  const hsize_t start[3] = {hsize_t(frame), 0, 0};
  const hsize_t count[3] = {1, hsize_t(height), hsize_t(width)};
  if (H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, count, nullptr) < 0) {
    *problem = h5::ErrorStackText();
    return false;
  }
  h5::Id memory_space(H5Screate_simple(3, count, nullptr));
  const hid_t memory_type = sizeof(T) == 1 ? H5T_NATIVE_UINT8 : H5T_NATIVE_UINT16;
  if (H5Dread(dataset, memory_type, memory_space.get(), file_space.get(), H5P_DEFAULT, out) < 0) {
    *problem = h5::ErrorStackText();
    return false;
  }
  return true;
}

// Reads a whole stack of `frames` frames into `out` (T's native type): the
// chunks' filters undone on every core by polescan, with the sizes checked
// (ReadRowChunks: HDF5's own path copies past its buffer when a chunk's
// filter mask is corrupt); frame by frame through HDF5 only for a layout it
// leaves to HDF5, or a stack of another sample type. Returns "frame N: why"
// for each frame that fails (empty when all read): the chunk path stops at
// the first, frame by frame every frame is tried.
template <typename T>
std::vector<std::string> ReadStackInto(hid_t dataset, int frames, int height, int width, T* out) {
  hsize_t failed_frame = 0;
  std::string why;
  switch (layout::ReadRowChunks(dataset, sizeof(T) == 1 ? H5T_NATIVE_UINT8 : H5T_NATIVE_UINT16, out, &failed_frame,
                                &why)) {
    case layout::RowChunkRead::kDone:
      return {};
    case layout::RowChunkRead::kFailed:
      return {"frame " + std::to_string(failed_frame) + ": " + layout::ChunkReadMessage(why)};
    case layout::RowChunkRead::kNotMine:
      break;
  }
  std::vector<std::string> problems;
  const std::size_t frame_size = std::size_t(height) * std::size_t(width);
  for (int f = 0; f < frames; ++f) {
    if (!ReadFrameInto(dataset, f, height, width, out + frame_size * std::size_t(f), &why)) {
      problems.push_back("frame " + std::to_string(f) + ": " + layout::ChunkReadMessage(why));
    }
  }
  return problems;
}

// Reads a texture of `count` samples as stored (uint8 when `narrow`, else
// uint16), widened to uint16.
bool ReadStoredTexture(hid_t dataset, bool narrow, std::size_t count, std::vector<std::uint16_t>* out,
                       std::string* problem) {
  out->assign(count, 0);
  if (!narrow) return layout::ReadWholeDataset(dataset, H5T_NATIVE_UINT16, out->data(), problem);
  std::vector<std::uint8_t> bytes(count);
  if (!layout::ReadWholeDataset(dataset, H5T_NATIVE_UINT8, bytes.data(), problem)) return false;
  std::copy(bytes.begin(), bytes.end(), out->begin());
  return true;
}

}  // namespace

std::vector<Violation> ValidateCaptureBundle(const std::string& path, const ValidationOptions& options) {
  ViolationSink sink(path, /*strict=*/false);
  h5::Id file = layout::OpenReadOnly(path, sink);
  if (!file.valid()) return sink.violations();
  CaptureMetadata metadata;
  std::vector<h5::Id> frames, textures;
  CaptureParser parser(file.get(), sink);
  if (!parser.Parse(&metadata, &frames, &textures)) return sink.violations();
  if (options.read_all_data) {
    for (std::size_t r = 0; r < metadata.rangefinders.size(); ++r) {
      const RangefinderCapture& rf = metadata.rangefinders[r];
      const std::string base = RangefinderPath(rf.id);
      if (frames[r].valid()) {
        const h5::DatasetInfo info = h5::DescribeDataset(frames[r].get());
        const int n = int(info.dims[0]), height = int(info.dims[1]), width = int(info.dims[2]);
        const std::size_t samples = std::size_t(n) * std::size_t(height) * std::size_t(width);
        const std::vector<std::string> problems =
            rf.pixel_type() == PixelType::kUint8
                ? ReadStackInto(frames[r].get(), n, height, width, std::vector<std::uint8_t>(samples).data())
                : ReadStackInto(frames[r].get(), n, height, width, std::vector<std::uint16_t>(samples).data());
        for (const std::string& problem : problems) sink.Fail(base + "/frames", problem);
      }
      if (textures[r].valid()) {
        const h5::DatasetInfo info = h5::DescribeDataset(textures[r].get());
        std::vector<std::uint16_t> buffer;
        std::string problem;
        if (!ReadStoredTexture(textures[r].get(), info.type_size == 1,
                               std::size_t(info.dims[0] * info.dims[1] * info.dims[2]), &buffer, &problem)) {
          sink.Fail(base + "/texture", problem);
        }
      }
    }
  }
  return sink.violations();
}

struct CaptureReader::Impl {
  std::string path;
  h5::Id file;
  CaptureMetadata metadata;
  std::vector<h5::Id> frames;
  std::vector<h5::Id> textures;
};

CaptureReader::CaptureReader(const std::string& path) : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  ViolationSink sink(path, /*strict=*/true);
  impl_->file = layout::OpenReadOnly(path, sink);
  CaptureParser parser(impl_->file.get(), sink);
  parser.Parse(&impl_->metadata, &impl_->frames, &impl_->textures);
}

CaptureReader::~CaptureReader() {
  if (!impl_) return;
  impl_->frames.clear();
  impl_->textures.clear();
}

const std::string& CaptureReader::path() const { return impl_->path; }
const CaptureMetadata& CaptureReader::metadata() const { return impl_->metadata; }

namespace {

template <typename T>
void RequireReadableAs(const std::string& file, const RangefinderCapture& rf, const char* what) {
  if (sizeof(T) == 1 && rf.pixel_type() == PixelType::kUint16) {
    throw InputError::At(file, RangefinderPath(rf.id) + "/" + what,
                         "a uint16 stack cannot be read as 8-bit without losing samples");
  }
}

}  // namespace

template <typename T>
Image<T> CaptureReader::ReadFrame(int rangefinder, int frame) const {
  const RangefinderCapture& rf = impl_->metadata.rangefinders.at(std::size_t(rangefinder));
  RequireReadableAs<T>(impl_->path, rf, "frames");
  if (frame < 0 || frame >= rf.num_frames()) throw InternalError("ReadFrame: frame index out of range");
  Image<T> image(rf.camera.width, rf.camera.height, 1);
  std::string problem;
  if (!ReadFrameInto(impl_->frames[std::size_t(rangefinder)].get(), frame, rf.camera.height, rf.camera.width,
                     image.data.data(), &problem)) {
    throw InputError::At(impl_->path, RangefinderPath(rf.id) + "/frames",
                         "frame " + std::to_string(frame) + ": " + layout::ChunkReadMessage(problem));
  }
  return image;
}

template <typename T>
std::vector<T> CaptureReader::ReadStack(int rangefinder) const {
  const RangefinderCapture& rf = impl_->metadata.rangefinders.at(std::size_t(rangefinder));
  RequireReadableAs<T>(impl_->path, rf, "frames");
  const std::size_t frame_size = std::size_t(rf.camera.width) * std::size_t(rf.camera.height);
  std::vector<T> stack(frame_size * std::size_t(rf.num_frames()));
  const std::vector<std::string> problems = ReadStackInto(impl_->frames[std::size_t(rangefinder)].get(),
                                                         rf.num_frames(), rf.camera.height, rf.camera.width, stack.data());
  if (!problems.empty()) throw InputError::At(impl_->path, RangefinderPath(rf.id) + "/frames", problems.front());
  return stack;
}

template <typename T>
Image<T> CaptureReader::ReadTexture(int rangefinder) const {
  const RangefinderCapture& rf = impl_->metadata.rangefinders.at(std::size_t(rangefinder));
  RequireReadableAs<T>(impl_->path, rf, "texture");
  Image<T> image(rf.camera.width, rf.camera.height, rf.texture_channels);
  const hid_t dataset = impl_->textures[std::size_t(rangefinder)].get();
  std::vector<std::uint16_t> samples;
  std::string problem;
  if (!ReadStoredTexture(dataset, h5::DescribeDataset(dataset).type_size == 1, image.data.size(), &samples, &problem)) {
    throw InputError::At(impl_->path, RangefinderPath(rf.id) + "/texture", problem);
  }
  std::copy(samples.begin(), samples.end(), image.data.begin());  // RequireReadableAs: no sample exceeds T
  return image;
}

StackStorage CaptureReader::stack_storage(int rangefinder) const {
  const RangefinderCapture& rf = impl_->metadata.rangefinders.at(std::size_t(rangefinder));
  StackStorage s;
  s.logical_bytes = std::uint64_t(rf.num_frames()) * std::uint64_t(rf.camera.width) * std::uint64_t(rf.camera.height) *
                    (rf.pixel_type() == PixelType::kUint8 ? 1 : 2);
  s.stored_bytes = H5Dget_storage_size(impl_->frames[std::size_t(rangefinder)].get());
  return s;
}

std::uint64_t CaptureReader::file_size() const {
  hsize_t size = 0;
  H5Fget_filesize(impl_->file.get(), &size);
  return size;
}

template Image<std::uint8_t> CaptureReader::ReadFrame<std::uint8_t>(int, int) const;
template Image<std::uint16_t> CaptureReader::ReadFrame<std::uint16_t>(int, int) const;
template std::vector<std::uint8_t> CaptureReader::ReadStack<std::uint8_t>(int) const;
template std::vector<std::uint16_t> CaptureReader::ReadStack<std::uint16_t>(int) const;
template Image<std::uint8_t> CaptureReader::ReadTexture<std::uint8_t>(int) const;
template Image<std::uint16_t> CaptureReader::ReadTexture<std::uint16_t>(int) const;

}  // namespace polescan
