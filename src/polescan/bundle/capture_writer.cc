#include <algorithm>
#include <filesystem>

#include "polescan/bundle/capture_bundle.h"
#include "polescan/bundle/internal/h5.h"
#include "polescan/bundle/internal/metadata_check.h"
#include "polescan/bundle/internal/shared_layout.h"
#include "polescan/util/atomic_file.h"
#include "polescan/util/json.h"

namespace polescan {

bool CaptureWriterOptions::Check(std::string* why) const {
  if (deflate_level < 0 || deflate_level > 9) {
    if (why) *why = "deflate_level must be in 0..9";
    return false;
  }
  return true;
}

namespace {

void WriteSequence(hid_t parent, const PatternSequence& sequence) {
  h5::Id group = h5::CreateGroup(parent, "sequence");
  std::vector<std::string> roles, axes, names;
  std::vector<std::int32_t> bits;
  std::vector<std::uint8_t> inverses;
  std::vector<double> phases, periods;
  for (const FrameSpec& f : sequence.frames) {
    roles.push_back(ToString(f.role));
    axes.push_back(ToString(f.axis));
    names.push_back(f.name);
    bits.push_back(f.bit);
    inverses.push_back(f.inverse ? 1 : 0);
    phases.push_back(f.phase_rad);
    periods.push_back(f.period_px);
  }
  h5::WriteStringDataset(group.get(), "role", roles);
  h5::WriteStringDataset(group.get(), "axis", axes);
  h5::WriteInt32Dataset(group.get(), "bit", bits);
  h5::WriteUint8Dataset(group.get(), "inverse", inverses);
  h5::WriteFloat64Dataset(group.get(), "phase_rad", {hsize_t(phases.size())}, phases.data());
  h5::WriteFloat64Dataset(group.get(), "period_px", {hsize_t(periods.size())}, periods.data());
  h5::WriteStringDataset(group.get(), "name", names);
  h5::Id axes_group = h5::CreateGroup(group.get(), "axes");
  for (const AxisCoding& a : sequence.axes) {
    h5::Id axis = h5::CreateGroup(axes_group.get(), ToString(a.axis));
    h5::WriteInt32Attribute(axis.get(), "code_bits", a.code_bits);
    h5::WriteFloat64Attribute(axis.get(), "stripe_width_px", a.stripe_width_px);
    h5::WriteFloat64Attribute(axis.get(), "offset_px", a.offset_px);
  }
}

}  // namespace

struct CaptureWriter::Impl {
  std::unique_ptr<AtomicOutput> output;
  CaptureMetadata metadata;
  CaptureWriterOptions options;
  h5::Id file;
  std::vector<h5::Id> frames;
  std::vector<h5::Id> textures;
  std::vector<std::vector<bool>> frame_written;
  std::vector<bool> texture_written;

  h5::Id CreateImageDataset(hid_t parent, const std::string& name, PixelType type, const std::vector<hsize_t>& dims,
                            const std::vector<hsize_t>& chunk) {
    // Shuffle only matters for uint16 stacks.
    const hid_t file_type = type == PixelType::kUint8 ? H5T_STD_U8LE : H5T_STD_U16LE;
    return layout::CreateChunkedDataset(parent, name, file_type, dims, chunk,
                                        options.shuffle && type == PixelType::kUint16, options.deflate_level);
  }

  template <typename T>
  void CheckImage(const Image<T>& image, int rf, int width, int height, int channels, const std::string& what) const {
    const RangefinderCapture& r = metadata.rangefinders.at(std::size_t(rf));
    const PixelType expected = r.pixel_type();
    const PixelType given = sizeof(T) == 1 ? PixelType::kUint8 : PixelType::kUint16;
    if (given != expected) {
      throw InputError(output->final_path() + ": " + RangefinderPath(r.id) + "/" + what + ": a " + ToString(given) +
                       " image for a " + ToString(expected) + " stack");
    }
    if (image.width != width || image.height != height || image.channels != channels ||
        image.data.size() != image.num_pixels() * std::size_t(channels)) {
      throw InputError(output->final_path() + ": " + RangefinderPath(r.id) + "/" + what + ": image is " +
                       std::to_string(image.width) + " x " + std::to_string(image.height) + " x " +
                       std::to_string(image.channels) + ", expected " + std::to_string(width) + " x " +
                       std::to_string(height) + " x " + std::to_string(channels));
    }
    if (sizeof(T) == 2 && r.bit_depth < 16) {
      const T limit = T((1u << r.bit_depth) - 1);
      if (*std::max_element(image.data.begin(), image.data.end()) > limit) {
        throw InputError(output->final_path() + ": " + RangefinderPath(r.id) + "/" + what + ": sample above " +
                         std::to_string(limit) + " in a " + std::to_string(r.bit_depth) + "-bit stack");
      }
    }
  }

  template <typename T>
  void WriteFrame(int rf, int frame, const Image<T>& image) {
    if (rf < 0 || rf >= int(frames.size())) throw InternalError("WriteFrame: rangefinder index out of range");
    const RangefinderCapture& r = metadata.rangefinders[std::size_t(rf)];
    if (frame < 0 || frame >= r.num_frames()) throw InternalError("WriteFrame: frame index out of range");
    CheckImage(image, rf, r.camera.width, r.camera.height, 1, "frames");
    const hid_t dataset = frames[std::size_t(rf)].get();
    h5::Id file_space(H5Dget_space(dataset));
    const hsize_t start[3] = {hsize_t(frame), 0, 0};
    const hsize_t count[3] = {1, hsize_t(r.camera.height), hsize_t(r.camera.width)};
    h5::Check(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, count, nullptr), "select frame");
    h5::Id memory_space(H5Screate_simple(3, count, nullptr));
    const hid_t memory_type = sizeof(T) == 1 ? H5T_NATIVE_UINT8 : H5T_NATIVE_UINT16;
    h5::Check(H5Dwrite(dataset, memory_type, memory_space.get(), file_space.get(), H5P_DEFAULT, image.data.data()),
              output->temp_path() + ": write frame " + std::to_string(frame) + " of " + r.id);
    frame_written[std::size_t(rf)][std::size_t(frame)] = true;
  }

  template <typename T>
  void WriteTexture(int rf, const Image<T>& image) {
    if (rf < 0 || rf >= int(textures.size())) throw InternalError("WriteTexture: rangefinder index out of range");
    const RangefinderCapture& r = metadata.rangefinders[std::size_t(rf)];
    CheckImage(image, rf, r.camera.width, r.camera.height, r.texture_channels, "texture");
    const hid_t memory_type = sizeof(T) == 1 ? H5T_NATIVE_UINT8 : H5T_NATIVE_UINT16;
    h5::Check(H5Dwrite(textures[std::size_t(rf)].get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, image.data.data()),
              output->temp_path() + ": write texture of " + r.id);
    texture_written[std::size_t(rf)] = true;
  }
};

CaptureWriter::CaptureWriter(const std::string& path, const CaptureMetadata& metadata,
                             const CaptureWriterOptions& options)
    : impl_(std::make_unique<Impl>()) {
  std::string why;
  if (!options.Check(&why)) throw InputError("capture writer: " + why);
  ViolationSink sink(path, /*strict=*/true);
  CheckMetadataSemantics(metadata, sink);
  h5::SilenceErrorPrinting();
  impl_->output = std::make_unique<AtomicOutput>(path);
  impl_->metadata = metadata;
  impl_->metadata.header.format_version = kCaptureFormatVersion;
  impl_->options = options;
  const CaptureMetadata& m = impl_->metadata;

  impl_->file = layout::CreateReproducibleFile(impl_->output->temp_path());
  const hid_t root = impl_->file.get();
  h5::WriteStringAttribute(root, "format_name", kCaptureFormatName);
  h5::WriteStringAttribute(root, "format_version", kCaptureFormatVersion);
  h5::WriteStringAttribute(root, "created_utc", m.header.created_utc);
  h5::WriteStringAttribute(root, "writer", m.header.writer);
  h5::WriteStringAttribute(root, "subject_id", m.header.subject_id);
  h5::WriteStringAttribute(root, "session_id", m.header.session_id);
  h5::WriteStringAttribute(root, "rig_id", m.header.rig_id);
  h5::WriteStringAttribute(root, "kind", ToString(m.header.kind));

  {
    h5::Id rig = h5::CreateGroup(root, "rig");
    h5::WriteStringAttribute(rig.get(), "rig_id", m.header.rig_id);
    h5::WriteInt32Attribute(rig.get(), "num_time_slots", m.num_time_slots);
    h5::WriteStringAttribute(rig.get(), "description_json", m.rig_description_json);
    h5::Id poles = h5::CreateGroup(rig.get(), "poles");
    for (const Pole& p : m.poles) {
      h5::Id pole = h5::CreateGroup(poles.get(), p.id);
      h5::WriteFloat64ArrayAttribute(pole.get(), "position_mm", {p.position_mm.x(), p.position_mm.y()});
      h5::WriteFloat64Attribute(pole.get(), "heading_rad", p.heading_rad);
      h5::WriteFloat64Attribute(pole.get(), "width_mm", p.width_mm);
      h5::WriteFloat64Attribute(pole.get(), "depth_mm", p.depth_mm);
      h5::WriteFloat64Attribute(pole.get(), "height_mm", p.height_mm);
    }
  }

  h5::Id rangefinders = h5::CreateGroup(root, "rangefinders");
  std::vector<std::string> ids;
  for (const RangefinderCapture& r : m.rangefinders) ids.push_back(r.id);
  h5::WriteStringArrayAttribute(rangefinders.get(), "ids", ids);
  for (const RangefinderCapture& r : m.rangefinders) {
    h5::Id group = h5::CreateGroup(rangefinders.get(), r.id);
    h5::WriteStringAttribute(group.get(), "pole", r.pole);
    h5::WriteInt32Attribute(group.get(), "time_slot", r.time_slot);
    layout::WriteCameraGroup(group.get(), r.camera, r.bit_depth);
    layout::WriteProjectorGroup(group.get(), r.projector, r.camera_from_projector);
    layout::WriteTransform(group.get(), "nominal_world_from_camera", r.nominal_world_from_camera);
    WriteSequence(group.get(), r.sequence);
    h5::WriteFloat64Dataset(group.get(), "timestamps_s", {hsize_t(r.timestamps_s.size())}, r.timestamps_s.data());
    h5::WriteFloat64Dataset(group.get(), "exposure_s", {hsize_t(r.exposure_s.size())}, r.exposure_s.data());
    const hsize_t h = hsize_t(r.camera.height), w = hsize_t(r.camera.width);
    impl_->frames.push_back(impl_->CreateImageDataset(group.get(), "frames", r.pixel_type(),
                                                      {hsize_t(r.num_frames()), h, w}, {1, h, w}));
    const hsize_t c = hsize_t(r.texture_channels);
    impl_->textures.push_back(impl_->CreateImageDataset(group.get(), "texture", r.pixel_type(), {h, w, c}, {h, w, c}));
    impl_->frame_written.emplace_back(std::size_t(r.num_frames()), false);
    impl_->texture_written.push_back(false);
  }

  layout::WriteProvenanceGroup(root, m.provenance);
}

CaptureWriter::~CaptureWriter() {
  if (!impl_) return;
  impl_->frames.clear();
  impl_->textures.clear();
  impl_->file.Reset();
  // impl_->output's destructor removes the temporary file unless committed.
}

void CaptureWriter::WriteFrame(int rangefinder, int frame, const ImageU8& image) {
  impl_->WriteFrame(rangefinder, frame, image);
}
void CaptureWriter::WriteFrame(int rangefinder, int frame, const ImageU16& image) {
  impl_->WriteFrame(rangefinder, frame, image);
}
void CaptureWriter::WriteTexture(int rangefinder, const ImageU8& image) { impl_->WriteTexture(rangefinder, image); }
void CaptureWriter::WriteTexture(int rangefinder, const ImageU16& image) { impl_->WriteTexture(rangefinder, image); }

void CaptureWriter::Commit() {
  const CaptureMetadata& m = impl_->metadata;
  for (std::size_t r = 0; r < m.rangefinders.size(); ++r) {
    for (std::size_t f = 0; f < impl_->frame_written[r].size(); ++f) {
      if (!impl_->frame_written[r][f]) {
        throw InternalError(impl_->output->final_path() + ": frame " + std::to_string(f) + " of rangefinder " +
                            m.rangefinders[r].id + " was never written");
      }
    }
    if (!impl_->texture_written[r]) {
      throw InternalError(impl_->output->final_path() + ": texture of rangefinder " + m.rangefinders[r].id +
                          " was never written");
    }
  }
  impl_->frames.clear();
  impl_->textures.clear();
  h5::Check(H5Fflush(impl_->file.get(), H5F_SCOPE_GLOBAL), "flush " + impl_->output->temp_path());
  h5::Check(H5Fclose(impl_->file.Release()), "close " + impl_->output->temp_path());
  impl_->output->Commit();
}

}  // namespace polescan
