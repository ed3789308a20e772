// Range bundles: the writer (format/range-bundle.md).
#include <algorithm>

#include "polescan/bundle/internal/chunk_filters.h"
#include "polescan/bundle/internal/h5.h"
#include "polescan/bundle/range_bundle.h"
#include "polescan/bundle/internal/range_check.h"
#include "polescan/bundle/internal/shared_layout.h"
#include "polescan/util/atomic_file.h"
#include "polescan/util/error.h"

namespace polescan {

bool RangeWriterOptions::Check(std::string* why) const {
  if (deflate_level < 0 || deflate_level > 9) {
    if (why) *why = "deflate_level must be in 0..9";
    return false;
  }
  if (chunk_rows < 1) {
    if (why) *why = "chunk_rows must be at least 1";
    return false;
  }
  return true;
}

namespace {

void WritePixels(hid_t group, const std::string& name, hid_t file_type, hid_t memory_type,
                 const std::vector<hsize_t>& dims, hsize_t chunk_rows, bool shuffle, int deflate_level,
                 const void* data) {
  std::vector<hsize_t> chunk = dims;
  chunk[0] = std::min(chunk_rows, dims[0]);
  h5::Id dataset = layout::CreateChunkedDataset(group, name, file_type, dims, chunk, shuffle, deflate_level);
  // The chunks filtered on every core (HDF5 runs its filters on one
  // thread); a conversion of types goes through HDF5.
  if (layout::WriteRowChunks(dataset.get(), memory_type, data)) return;
  h5::Check(H5Dwrite(dataset.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write " + name);
}

void WriteRangeImage(hid_t rangefinders, const RangeImage& r, const RangeWriterOptions& options) {
  h5::Id group = h5::CreateGroup(rangefinders, r.id);
  const hid_t g = group.get();
  h5::WriteStringAttribute(g, "pole", r.pole);
  h5::WriteInt32Attribute(g, "time_slot", r.time_slot);
  h5::WriteInt32Attribute(g, "width", r.width);
  h5::WriteInt32Attribute(g, "height", r.height);
  std::vector<std::string> axes;
  for (const PatternAxis axis : r.coded_axes) axes.push_back(ToString(axis));
  h5::WriteStringArrayAttribute(g, "coded_axes", axes);
  h5::WriteInt32Attribute(g, "bit_depth", r.bit_depth);
  h5::WriteInt32Attribute(g, "texture_channels", r.texture_channels);
  for (const MaskBitInfo& bit : kMaskBits) h5::WriteInt64Attribute(g, bit.attribute, r.counts.*bit.count);
  layout::WriteCameraGroup(g, r.camera, r.bit_depth);
  layout::WriteProjectorGroup(g, r.projector, r.camera_from_projector);
  layout::WriteTransform(g, "nominal_world_from_camera", r.nominal_world_from_camera);

  const hsize_t h = hsize_t(r.height), w = hsize_t(r.width), rows = hsize_t(options.chunk_rows);
  const int level = options.deflate_level;
  WritePixels(g, "xyz_mm", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {h, w, 3}, rows, true, level, r.xyz_mm.data());
  // [row, column, axis] on disk from one plane per axis in memory.
  const std::size_t n = r.num_pixels(), num_axes = r.coded_axes.size();
  std::vector<float> interleaved(n * num_axes);
  for (std::size_t a = 0; a < num_axes; ++a) {
    const float* plane = r.projector_px[a].data();
    for (std::size_t i = 0; i < n; ++i) interleaved[i * num_axes + a] = plane[i];
  }
  WritePixels(g, "projector_px", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {h, w, hsize_t(num_axes)}, rows, true, level,
              interleaved.data());
  WritePixels(g, "contrast", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {h, w}, rows, true, level, r.contrast.data());
  WritePixels(g, "residual_px", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {h, w}, rows, true, level, r.residual_px.data());
  WritePixels(g, "mask", H5T_STD_U8LE, H5T_NATIVE_UINT8, {h, w}, rows, false, level, r.mask.data());
  if (!r.estimate.empty()) {
    WritePixels(g, "estimate", H5T_STD_U8LE, H5T_NATIVE_UINT8, {h, w}, rows, false, level, r.estimate.data());
    WritePixels(g, "reason", H5T_STD_U8LE, H5T_NATIVE_UINT8, {h, w}, rows, false, level, r.reason.data());
  }
  // uint8 on disk for bit depths up to 8 (samples were checked to fit).
  const bool wide = r.bit_depth > 8;
  WritePixels(g, "texture", wide ? H5T_STD_U16LE : H5T_STD_U8LE, H5T_NATIVE_UINT16,
              {h, w, hsize_t(r.texture_channels)}, rows, wide, level, r.texture.data.data());
}

}  // namespace

void WriteRangeBundle(const std::string& path, const RangeBundle& bundle, const RangeWriterOptions& options) {
  std::string why;
  if (!options.Check(&why)) throw InputError("range writer: " + why);
  {
    // The caller built the bundle: a violation is polescan's own fault.
    ViolationSink sink(path, /*strict=*/false);
    CheckRangeHeader(bundle, sink);
    if (sink.ok()) {
      for (const RangeImage& r : bundle.rangefinders) CheckRangePixels(r, /*minor=*/1, sink);
    }
    if (!sink.ok()) {
      const Violation& first = sink.violations().front();
      const std::size_t more = sink.violations().size() - 1;
      throw InternalError(JoinLocation(path, first.path, first.message) +
                          (more ? " (and " + std::to_string(more) + " more violation" + (more == 1 ? ")" : "s)") : ""));
    }
  }
  h5::SilenceErrorPrinting();
  AtomicOutput output(path);
  {
    h5::Id file = layout::CreateReproducibleFile(output.temp_path());
    const hid_t root = file.get();
    h5::WriteStringAttribute(root, "format_name", kRangeFormatName);
    h5::WriteStringAttribute(root, "format_version", kRangeFormatVersion);
    h5::WriteStringAttribute(root, "created_utc", bundle.created_utc);
    h5::WriteStringAttribute(root, "writer", bundle.writer);
    h5::WriteStringAttribute(root, "subject_id", bundle.subject_id);
    h5::WriteStringAttribute(root, "session_id", bundle.session_id);
    h5::WriteStringAttribute(root, "rig_id", bundle.rig_id);
    h5::WriteStringAttribute(root, "kind", ToString(bundle.kind));
    h5::WriteStringAttribute(root, "source_capture", bundle.source_capture);
    h5::WriteStringAttribute(root, "source_capture_sha256", bundle.source_capture_sha256);
    {
      h5::Id rangefinders = h5::CreateGroup(root, "rangefinders");
      std::vector<std::string> ids;
      for (const RangeImage& r : bundle.rangefinders) ids.push_back(r.id);
      h5::WriteStringArrayAttribute(rangefinders.get(), "ids", ids);
      for (const RangeImage& r : bundle.rangefinders) WriteRangeImage(rangefinders.get(), r, options);
    }
    layout::WriteProvenanceGroup(root, bundle.provenance);
    h5::Check(H5Fclose(file.Release()), "close " + output.temp_path());
  }
  output.Commit();
}

}  // namespace polescan
