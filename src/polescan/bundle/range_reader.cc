// Range bundles: the reader and the validator (format/range-bundle.md).
#include <cstdio>

#include "polescan/bundle/internal/chunk_filters.h"
#include "polescan/bundle/internal/h5.h"
#include "polescan/bundle/range_bundle.h"
#include "polescan/bundle/internal/range_check.h"
#include "polescan/bundle/internal/shared_layout.h"
#include "polescan/util/error.h"

namespace polescan {

namespace {

using layout::DimsText;
using layout::Join;

class RangeParser : public layout::Parser {
 public:
  using layout::Parser::Parser;

  // Returns false when the file is too broken to go on (another format or major version).
  bool Parse(RangeBundle* b, bool pixels, int* minor, bool maps = false);

 private:
  // Returns true when every pixel dataset was read (or, without pixels, found fit to be).
  bool Rangefinder(hid_t g, const std::string& path, bool pixels, bool maps, RangeImage* r);
  // A pixel dataset: dtype (class and size), shape, storage in whole-row
  // chunks. Reads it into `out` (memory_type) when `out` is given.
  bool PixelDataset(hid_t g, const std::string& path, const std::string& name, H5T_class_t type_class,
                    std::size_t type_size, const std::vector<hsize_t>& dims, hid_t memory_type, void* out);
};

std::string DtypeName(H5T_class_t type_class, std::size_t size) {
  h5::DatasetInfo info;
  info.type_class = type_class;
  info.type_size = size;
  return info.TypeName();
}

bool RangeParser::PixelDataset(hid_t g, const std::string& path, const std::string& name, H5T_class_t type_class,
                               std::size_t type_size, const std::vector<hsize_t>& dims, hid_t memory_type, void* out) {
  const std::string dataset_path = Join(path, name);
  auto dataset = OpenDataset(g, path, name);
  if (!dataset) return false;
  const h5::DatasetInfo info = h5::DescribeDataset(dataset->get());
  if (info.type_class != type_class || info.type_size != type_size || (type_class == H5T_INTEGER && info.is_signed)) {
    Fail(dataset_path, "dtype " + info.TypeName() + ", expected " + DtypeName(type_class, type_size));
    return false;
  }
  if (info.dims != dims) {
    Fail(dataset_path, "shape " + DimsText(info.dims) + ", expected " + DimsText(dims));
    return false;
  }
  // Whole rows per chunk: any number of rows, every column and channel.
  std::vector<hsize_t> expected_chunk = dims;
  const std::vector<hsize_t> chunk = h5::ChunkDims(dataset->get());
  if (chunk.size() == dims.size() && chunk[0] >= 1 && chunk[0] <= dims[0]) expected_chunk[0] = chunk[0];
  CheckStorage(dataset->get(), dataset_path, expected_chunk, "blocks of whole rows");
  if (!out) return true;
  // The chunks' filters undone on every core, where the storage is the
  // writer's own.
  std::string problem;
  if (!layout::ReadWholeDataset(dataset->get(), memory_type, out, &problem)) {
    Fail(dataset_path, problem);
    return false;
  }
  return true;
}

bool RangeParser::Rangefinder(hid_t g, const std::string& path, bool pixels, bool maps, RangeImage* r) {
  if (auto pole = String(g, path, "pole")) r->pole = *pole;
  if (auto slot = Integer(g, path, "time_slot", 0, 255)) r->time_slot = int(*slot);
  auto width = Integer(g, path, "width", 1, kMaxImageSide);
  auto height = Integer(g, path, "height", 1, kMaxImageSide);
  if (auto axes = Strings(g, path, "coded_axes")) {
    for (const std::string& text : *axes) {
      PatternAxis axis = PatternAxis::kNone;
      if (!PatternAxisFromString(text, &axis) || axis == PatternAxis::kNone) {
        Fail(path, "coded_axes: unknown axis \"" + text + "\" (u or v)");
        continue;
      }
      r->coded_axes.push_back(axis);
    }
  }
  auto bit_depth = Integer(g, path, "bit_depth", 1, 16);
  if (bit_depth) r->bit_depth = int(*bit_depth);
  auto channels = Integer(g, path, "texture_channels", 1, 3);
  if (channels) r->texture_channels = int(*channels);
  for (const MaskBitInfo& bit : kMaskBits) {
    if (auto count = Integer(g, path, bit.attribute, 0, std::int64_t(kMaxImageSide) * kMaxImageSide)) {
      r->counts.*bit.count = *count;
    }
  }
  int camera_bit_depth = r->bit_depth;
  const bool lens = CameraGroup(g, path, &r->camera, &camera_bit_depth);
  if (bit_depth && camera_bit_depth != r->bit_depth) {
    Fail(path, "bit_depth " + std::to_string(r->bit_depth) + " differs from camera@bit_depth " +
                   std::to_string(camera_bit_depth));
  }
  ProjectorGroup(g, path, &r->projector, &r->camera_from_projector);
  if (auto t = Transform(g, path, "nominal_world_from_camera")) r->nominal_world_from_camera = *t;
  if (!width || !height) return false;
  r->width = int(*width);
  r->height = int(*height);
  if (lens && (r->camera.width != r->width || r->camera.height != r->height)) {
    Fail(path, "width x height " + std::to_string(r->width) + " x " + std::to_string(r->height) +
                   " differs from the camera's " + std::to_string(r->camera.width) + " x " +
                   std::to_string(r->camera.height));
    return false;
  }

  // Pixel datasets; shapes follow from width, height, axes and channels.
  const hsize_t h = hsize_t(r->height), w = hsize_t(r->width);
  const std::size_t n = r->num_pixels(), num_axes = r->coded_axes.size();
  if (pixels) {
    r->xyz_mm.resize(3 * n);
    r->contrast.resize(n);
    r->residual_px.resize(n);
  }
  if (pixels || maps) r->mask.resize(n);
  bool complete = true;
  complete &= PixelDataset(g, path, "xyz_mm", H5T_FLOAT, 4, {h, w, 3}, H5T_NATIVE_FLOAT,
                           pixels ? r->xyz_mm.data() : nullptr);
  if (num_axes == 0) {
    complete = false;  // coded_axes unusable: reported above
  } else {
    std::vector<float> interleaved(pixels ? n * num_axes : 0);
    const bool read = PixelDataset(g, path, "projector_px", H5T_FLOAT, 4, {h, w, hsize_t(num_axes)},
                                   H5T_NATIVE_FLOAT, pixels ? interleaved.data() : nullptr);
    complete &= read;
    if (read && pixels) {
      r->projector_px.assign(num_axes, std::vector<float>(n));
      for (std::size_t a = 0; a < num_axes; ++a) {
        float* plane = r->projector_px[a].data();
        for (std::size_t i = 0; i < n; ++i) plane[i] = interleaved[i * num_axes + a];
      }
    }
  }
  complete &= PixelDataset(g, path, "contrast", H5T_FLOAT, 4, {h, w}, H5T_NATIVE_FLOAT,
                           pixels ? r->contrast.data() : nullptr);
  complete &= PixelDataset(g, path, "residual_px", H5T_FLOAT, 4, {h, w}, H5T_NATIVE_FLOAT,
                           pixels ? r->residual_px.data() : nullptr);
  complete &= PixelDataset(g, path, "mask", H5T_INTEGER, 1, {h, w}, H5T_NATIVE_UINT8,
                           pixels || maps ? r->mask.data() : nullptr);
  // From format 1.1, both or neither (optional).
  const bool has_estimate = H5Lexists(g, "estimate", H5P_DEFAULT) > 0;
  const bool has_reason = H5Lexists(g, "reason", H5P_DEFAULT) > 0;
  if (has_estimate != has_reason) {
    Fail(path, has_estimate ? "estimate without reason (both or neither)" : "reason without estimate (both or neither)");
  } else if (has_estimate) {
    if (pixels || maps) {
      r->estimate.resize(n);
      r->reason.resize(n);
    }
    complete &= PixelDataset(g, path, "estimate", H5T_INTEGER, 1, {h, w}, H5T_NATIVE_UINT8,
                             pixels || maps ? r->estimate.data() : nullptr);
    complete &= PixelDataset(g, path, "reason", H5T_INTEGER, 1, {h, w}, H5T_NATIVE_UINT8,
                             pixels || maps ? r->reason.data() : nullptr);
  }
  if (channels && (*channels == 1 || *channels == 3) && bit_depth) {
    if (pixels) r->texture = ImageU16(r->width, r->height, r->texture_channels);
    complete &= PixelDataset(g, path, "texture", H5T_INTEGER, r->bit_depth <= 8 ? 1 : 2,
                             {h, w, hsize_t(r->texture_channels)}, H5T_NATIVE_UINT16,
                             pixels ? r->texture.data.data() : nullptr);
  } else {
    complete = false;
  }
  return complete;
}

bool RangeParser::Parse(RangeBundle* b, bool pixels, int* minor, bool maps) {
  const hid_t root = file();
  auto version = FormatIdentity(kRangeFormatName, kRangeFormatMajor);
  if (!version) return false;
  b->format_version = *version;
  int major = 0, patch = 0;
  std::sscanf(version->c_str(), "%d.%d.%d", &major, minor, &patch);
  CheckLinks();

  auto text = [&](const std::string& name, std::string* out) {
    if (auto v = String(root, "/", name)) *out = *v;
  };
  text("created_utc", &b->created_utc);
  text("writer", &b->writer);
  text("subject_id", &b->subject_id);
  text("session_id", &b->session_id);
  text("rig_id", &b->rig_id);
  text("source_capture", &b->source_capture);
  text("source_capture_sha256", &b->source_capture_sha256);
  if (auto kind = String(root, "/", "kind")) {
    if (*kind == "subject") b->kind = CaptureKind::kSubject;
    else if (*kind == "calibration-target") b->kind = CaptureKind::kCalibrationTarget;
    else Fail("/", "kind \"" + *kind + "\", expected \"subject\" or \"calibration-target\"");
  }

  std::vector<bool> complete;  // per rangefinder read: its pixel data is all there
  if (auto group = OpenGroup(root, "/", "rangefinders")) {
    for (const std::string& id : RangefinderIds(group->get(), std::size_t(kMaxRangefinders))) {
      const std::string path = Join(kRangefindersGroup, id);
      auto rf_group = OpenGroup(group->get(), kRangefindersGroup, id);
      if (!rf_group) continue;
      RangeImage r;
      r.id = id;
      complete.push_back(Rangefinder(rf_group->get(), path, pixels, maps, &r));
      b->rangefinders.push_back(std::move(r));
    }
  }
  ProvenanceGroup(&b->provenance);

  // Semantic checks only on what parsed, so that one broken field is not
  // reported again as its defaults' violations.
  if (ok()) CheckRangeHeader(*b, sink());
  if (pixels) {
    for (std::size_t i = 0; i < b->rangefinders.size(); ++i) {
      if (complete[i]) CheckRangePixels(b->rangefinders[i], *minor, sink());
    }
  }
  return true;
}

}  // namespace

RangeBundle ReadRangeBundle(const std::string& path, const RangeReadOptions& options) {
  ViolationSink sink(path, /*strict=*/true);
  h5::Id file = layout::OpenReadOnly(path, sink);
  RangeBundle bundle;
  int minor = 0;
  RangeParser parser(file.get(), sink);
  parser.Parse(&bundle, options.pixels, &minor, options.maps);
  return bundle;
}

std::vector<Violation> ValidateRangeBundle(const std::string& path) {
  ViolationSink sink(path, /*strict=*/false);
  h5::Id file = layout::OpenReadOnly(path, sink);
  if (!file.valid()) return sink.violations();
  RangeBundle bundle;
  int minor = 0;
  RangeParser parser(file.get(), sink);
  parser.Parse(&bundle, /*pixels=*/true, &minor);
  return sink.violations();
}

std::string ReadFormatName(const std::string& path) {
  ViolationSink sink(path, /*strict=*/false);
  h5::Id file = layout::OpenReadOnly(path, sink);
  if (!file.valid()) return "";
  std::string problem;
  const auto name = h5::ReadStringAttribute(file.get(), "format_name", &problem);
  return name ? *name : "";
}

}  // namespace polescan
