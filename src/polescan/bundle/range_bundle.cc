// Range bundles: writer, reader and validator. One set of checks serves all
// three: the writer runs them on the bundle before it writes anything, the
// reader stops at the first violation (strict sink), the validator collects
// them all.
#include "polescan/bundle/range_bundle.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>

#include "polescan/bundle/chunk_filters.h"
#include "polescan/bundle/h5.h"
#include "polescan/bundle/metadata_check.h"
#include "polescan/bundle/shared_layout.h"
#include "polescan/util/atomic_file.h"
#include "polescan/util/error.h"
#include "polescan/util/time.h"

namespace polescan {

// ---- in-memory helpers -----------------------------------------------------

RangeMaskCounts RangeMaskCounts::Of(const std::vector<std::uint8_t>& mask) {
  std::int64_t per_bit[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  for (const std::uint8_t m : mask) {
    for (int b = 0; b < 8; ++b) per_bit[b] += (m >> b) & 1;
  }
  RangeMaskCounts c;
  c.valid = per_bit[0];
  c.low_contrast = per_bit[1];
  c.saturated = per_bit[2];
  c.impossible_code = per_bit[3];
  c.unreliable_bit = per_bit[4];
  c.inconsistent = per_bit[5];
  c.interfered = per_bit[6];
  return c;
}

bool RangeMaskCounts::operator==(const RangeMaskCounts& o) const {
  return valid == o.valid && low_contrast == o.low_contrast && saturated == o.saturated &&
         impossible_code == o.impossible_code && unreliable_bit == o.unreliable_bit && inconsistent == o.inconsistent &&
         interfered == o.interfered;
}

void RangeImage::AllocatePixels() {
  const std::size_t n = num_pixels();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  xyz_mm.assign(3 * n, nan);
  projector_px.assign(coded_axes.size(), std::vector<float>(n, nan));
  contrast.assign(n, 0.0f);
  residual_px.assign(n, nan);
  mask.assign(n, 0);
  estimate.assign(n, 0);
  reason.assign(n, 0);
  texture = ImageU16(width, height, texture_channels, 0);
  counts = RangeMaskCounts();
}

void RangeImage::MaskPixel(std::size_t i, RangeReason why) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  mask[i] = MaskBitOf(why);
  if (!estimate.empty()) estimate[i] = std::uint8_t(RangeEstimate::kNone);
  if (!reason.empty()) reason[i] = std::uint8_t(why);
  xyz_mm[3 * i] = xyz_mm[3 * i + 1] = xyz_mm[3 * i + 2] = nan;
  for (std::vector<float>& axis : projector_px) axis[i] = nan;
  residual_px[i] = nan;
}

int RangeReasonTable::RegionOf(int x, int y, int width, int height) {
  return 3 * std::min(2, 3 * y / std::max(1, height)) + std::min(2, 3 * x / std::max(1, width));
}

RangeReasonTable RangeReasonTable::Of(const RangeImage& image) {
  RangeReasonTable t;
  if (image.reason.size() != image.num_pixels() || image.estimate.size() != image.num_pixels()) return t;
  t.pixels = std::int64_t(image.num_pixels());
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      const std::size_t i = std::size_t(y) * std::size_t(image.width) + std::size_t(x);
      const int region = RegionOf(x, y, image.width, image.height);
      const int reason = std::min<int>(image.reason[i], kRangeReasonCount - 1);
      const int estimate = std::min<int>(image.estimate[i], kRangeEstimateCount - 1);
      ++t.region_pixels[region];
      ++t.estimate[image.mask[i] == kRangeValid ? estimate : 0];
      if (image.mask[i] == kRangeValid) {
        ++t.region_valid[region];
        ++t.fell_back[reason];
      } else {
        ++t.reason[reason];
        ++t.region_reason[region][reason];
      }
    }
  }
  return t;
}

void RangeReasonTable::Add(const RangeReasonTable& o) {
  pixels += o.pixels;
  for (int k = 0; k < kRangeReasonCount; ++k) {
    reason[k] += o.reason[k];
    fell_back[k] += o.fell_back[k];
  }
  for (int k = 0; k < kRangeEstimateCount; ++k) estimate[k] += o.estimate[k];
  for (int r = 0; r < kRegions; ++r) {
    region_pixels[r] += o.region_pixels[r];
    region_valid[r] += o.region_valid[r];
    for (int k = 0; k < kRangeReasonCount; ++k) region_reason[r][k] += o.region_reason[r][k];
  }
}

int RangeImage::AxisIndex(PatternAxis axis) const {
  for (std::size_t a = 0; a < coded_axes.size(); ++a) {
    if (coded_axes[a] == axis) return int(a);
  }
  return -1;
}

int RangeBundle::FindRangefinder(const std::string& id) const {
  for (int i = 0; i < int(rangefinders.size()); ++i) {
    if (rangefinders[std::size_t(i)].id == id) return i;
  }
  return -1;
}

RangeBundle MakeRangeBundleHeader(const CaptureMetadata& capture, const std::string& capture_path,
                                  const std::string& capture_sha256, const std::string& writer,
                                  const Provenance& provenance) {
  RangeBundle b;
  b.created_utc = capture.header.created_utc;
  b.writer = writer;
  b.subject_id = capture.header.subject_id;
  b.session_id = capture.header.session_id;
  b.rig_id = capture.header.rig_id;
  b.kind = capture.header.kind;
  b.source_capture = capture_path;
  b.source_capture_sha256 = capture_sha256;
  b.provenance = provenance;
  for (const RangefinderCapture& rf : capture.rangefinders) {
    RangeImage image;
    image.id = rf.id;
    image.pole = rf.pole;
    image.time_slot = rf.time_slot;
    image.width = rf.camera.width;
    image.height = rf.camera.height;
    image.camera = rf.camera;
    image.projector = rf.projector;
    image.camera_from_projector = rf.camera_from_projector;
    image.nominal_world_from_camera = rf.nominal_world_from_camera;
    for (const AxisCoding& axis : rf.sequence.axes) image.coded_axes.push_back(axis.axis);
    image.bit_depth = rf.bit_depth;
    image.texture_channels = rf.texture_channels;
    image.AllocatePixels();
    b.rangefinders.push_back(std::move(image));
  }
  return b;
}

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

using layout::DimsText;
using layout::Join;

// Mask bits, the summary attribute counting each, and its counter.
struct MaskBitInfo {
  std::uint8_t bit;
  const char* attribute;
  std::int64_t RangeMaskCounts::*count;
};
constexpr MaskBitInfo kMaskBits[] = {
    {kRangeValid, "valid_pixels", &RangeMaskCounts::valid},
    {kRangeLowContrast, "low_contrast_pixels", &RangeMaskCounts::low_contrast},
    {kRangeSaturated, "saturated_pixels", &RangeMaskCounts::saturated},
    {kRangeImpossibleCode, "impossible_code_pixels", &RangeMaskCounts::impossible_code},
    {kRangeUnreliableBit, "unreliable_bit_pixels", &RangeMaskCounts::unreliable_bit},
    {kRangeInconsistent, "inconsistent_pixels", &RangeMaskCounts::inconsistent},
    {kRangeInterfered, "interfered_pixels", &RangeMaskCounts::interfered},
};

bool IsLowerHex64(const std::string& text) {
  if (text.size() != 64) return false;
  for (const char c : text) {
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  }
  return true;
}

bool IsRigid(const Rigid3d& t) {
  Rigid3d out;
  return Rigid3d::FromMatrix(t.ToMatrix(), &out, nullptr);
}

bool CodedAxesAgree(const std::vector<PatternAxis>& axes, CodedAxes coded) {
  std::set<PatternAxis> set(axes.begin(), axes.end());
  const std::set<PatternAxis> expected = coded == CodedAxes::kU   ? std::set<PatternAxis>{PatternAxis::kU}
                                         : coded == CodedAxes::kV ? std::set<PatternAxis>{PatternAxis::kV}
                                                                  : std::set<PatternAxis>{PatternAxis::kU, PatternAxis::kV};
  return set == expected;
}

std::string AxesText(const std::vector<PatternAxis>& axes) {
  std::string text = "[";
  for (std::size_t a = 0; a < axes.size(); ++a) text += (a ? ", " : "") + ("\"" + ToString(axes[a]) + "\"");
  return text + "]";
}

// Header fields, models and sizes: everything but the pixel values.
void CheckHeader(const RangeBundle& b, ViolationSink& sink) {
  if (!IsUtcIso8601(b.created_utc)) sink.Fail("/", "created_utc \"" + b.created_utc + "\" is not ISO 8601 UTC");
  if (b.writer.empty()) sink.Fail("/", "writer is empty");
  if (b.subject_id.empty()) sink.Fail("/", "subject_id is empty");
  if (b.session_id.empty()) sink.Fail("/", "session_id is empty");
  if (b.rig_id.empty()) sink.Fail("/", "rig_id is empty");
  if (b.source_capture.empty()) sink.Fail("/", "source_capture is empty");
  if (!IsLowerHex64(b.source_capture_sha256)) {
    sink.Fail("/", "source_capture_sha256 \"" + b.source_capture_sha256 + "\" is not 64 lowercase hex digits");
  }
  if (b.rangefinders.empty()) sink.Fail(kRangefindersGroup, "a bundle needs at least one rangefinder");
  if (b.rangefinders.size() > std::size_t(kMaxRangefinders)) {
    sink.Fail(kRangefindersGroup, "more than " + std::to_string(kMaxRangefinders) + " rangefinders");
  }
  std::set<std::string> ids;
  for (const RangeImage& r : b.rangefinders) {
    if (r.id.empty() || r.id.find('/') != std::string::npos || r.id == "." || !ids.insert(r.id).second) {
      sink.Fail(kRangefindersGroup, "rangefinder id \"" + r.id + "\" is empty, repeated or contains '/'");
      continue;
    }
    const std::string path = RangefinderPath(r.id);
    if (r.pole.empty()) sink.Fail(path, "pole is empty");
    if (r.time_slot < 0 || r.time_slot > 255) sink.Fail(path, "time_slot " + std::to_string(r.time_slot) + " outside 0..255");
    if (r.width < 1 || r.height < 1 || r.width > kMaxImageSide || r.height > kMaxImageSide) {
      sink.Fail(path, "image size " + std::to_string(r.width) + " x " + std::to_string(r.height) + " outside 1.." +
                          std::to_string(kMaxImageSide));
    }
    if (r.width != r.camera.width || r.height != r.camera.height) {
      sink.Fail(path, "width x height " + std::to_string(r.width) + " x " + std::to_string(r.height) +
                          " differs from the camera's " + std::to_string(r.camera.width) + " x " +
                          std::to_string(r.camera.height));
    }
    const std::string camera_problem = r.camera.Validate();
    if (!camera_problem.empty()) sink.Fail(path + "/camera", camera_problem);
    if (r.bit_depth < 1 || r.bit_depth > 16) sink.Fail(path, "bit_depth must be in 1..16");
    const std::string projector_problem = r.projector.lens.Validate();
    if (!projector_problem.empty()) sink.Fail(path + "/projector", projector_problem);
    if (!IsRigid(r.camera_from_projector)) sink.Fail(path + "/projector/camera_from_projector", "not a rigid transform");
    if (!IsRigid(r.nominal_world_from_camera)) sink.Fail(path + "/nominal_world_from_camera", "not a rigid transform");
    if (r.coded_axes.empty() || r.coded_axes.size() > 2 ||
        std::set<PatternAxis>(r.coded_axes.begin(), r.coded_axes.end()).size() != r.coded_axes.size() ||
        std::set<PatternAxis>(r.coded_axes.begin(), r.coded_axes.end()).count(PatternAxis::kNone)) {
      sink.Fail(path, "coded_axes " + AxesText(r.coded_axes) + " must list \"u\" and/or \"v\", each once");
    } else if (!CodedAxesAgree(r.coded_axes, r.projector.coded_axes)) {
      sink.Fail(path, "coded_axes " + AxesText(r.coded_axes) + " are not the projector's coded_axes \"" +
                          ToString(r.projector.coded_axes) + "\"");
    }
    if (r.texture_channels != 1 && r.texture_channels != 3) sink.Fail(path, "texture_channels must be 1 or 3");
  }
  if (b.provenance.tool.empty()) sink.Fail(kProvenanceGroup, "tool is empty");
  if (b.provenance.version.empty()) sink.Fail(kProvenanceGroup, "version is empty");
}

// Counts the pixels breaking one rule and remembers the first.
class PixelRule {
 public:
  PixelRule(std::string path, std::string what, int width) : path_(std::move(path)), what_(std::move(what)), width_(width) {}
  void Add(std::size_t pixel) {
    if (count_++ == 0) first_ = pixel;
  }
  void Report(ViolationSink& sink) const {
    if (count_ == 0) return;
    sink.Fail(path_, std::to_string(count_) + (count_ == 1 ? " pixel " : " pixels ") + what_ + ", first at row " +
                         std::to_string(first_ / std::size_t(width_)) + ", column " +
                         std::to_string(first_ % std::size_t(width_)));
  }

 private:
  std::string path_, what_;
  int width_;
  std::size_t count_ = 0, first_ = 0;
};

// The pixel arrays: sizes, the mask's rules, and the other arrays against it.
// `minor` is the file's minor version: bit 128 is reserved in 1.0 and 1.1.
void CheckPixels(const RangeImage& r, int minor, ViolationSink& sink) {
  const std::string path = RangefinderPath(r.id);
  if (r.width < 1 || r.height < 1 || r.width > kMaxImageSide || r.height > kMaxImageSide) return;
  const std::size_t n = r.num_pixels();
  bool sized = true;
  auto size_rule = [&](bool ok, const std::string& name, const std::string& expected) {
    if (!ok) {
      sink.Fail(Join(path, name), "holds the wrong number of values for " + std::to_string(r.width) + " x " +
                                      std::to_string(r.height) + " pixels (expected " + expected + ")");
      sized = false;
    }
  };
  size_rule(r.xyz_mm.size() == 3 * n, "xyz_mm", "3 per pixel");
  bool projector_sized = r.projector_px.size() == r.coded_axes.size();
  for (const std::vector<float>& plane : r.projector_px) projector_sized = projector_sized && plane.size() == n;
  size_rule(projector_sized, "projector_px", "one plane of 1 per pixel for each coded axis");
  size_rule(r.contrast.size() == n, "contrast", "1 per pixel");
  size_rule(r.residual_px.size() == n, "residual_px", "1 per pixel");
  size_rule(r.mask.size() == n, "mask", "1 per pixel");
  // estimate and reason: both or neither (a format 1.0 file has neither).
  const bool maps = !r.estimate.empty() || !r.reason.empty();
  if (maps) {
    size_rule(r.estimate.size() == n, "estimate", "1 per pixel");
    size_rule(r.reason.size() == n, "reason", "1 per pixel");
  }
  size_rule(r.texture.width == r.width && r.texture.height == r.height && r.texture.channels == r.texture_channels &&
                r.texture.data.size() == n * std::size_t(r.texture_channels),
            "texture", std::to_string(r.texture_channels) + " per pixel");
  if (!sized) return;

  const std::string mask_path = Join(path, "mask"), xyz_path = Join(path, "xyz_mm");
  PixelRule no_reason(mask_path, "with mask 0 (every pixel is valid or says why not)", r.width);
  PixelRule valid_and_reason(mask_path, "combining bit 1 (valid) with another bit", r.width);
  PixelRule reserved(mask_path, "with bit 128 set, reserved in format 1.x", r.width);
  const std::string estimate_path = Join(path, "estimate"), reason_path = Join(path, "reason");
  PixelRule estimate_unknown(estimate_path, "with a value above 5 (unknown estimate)", r.width);
  PixelRule estimate_valid(estimate_path, "0 on a valid pixel or not 0 on an invalid one", r.width);
  PixelRule reason_unknown(reason_path, "with a value above 12 (unknown reason)", r.width);
  PixelRule reason_invalid(reason_path, "0 on an invalid pixel, or a reason whose mask bit the pixel lacks", r.width);
  PixelRule reason_valid(reason_path, "on a valid pixel, not one a fallback follows (few_edges, fit_inconsistent, "
                                      "failed_neighbours) nor 0", r.width);
  PixelRule xyz_finite_invalid(xyz_path, "not NaN where the mask says invalid (bit 1 clear)", r.width);
  PixelRule xyz_not_finite_valid(xyz_path, "not finite where the mask says valid (bit 1 set)", r.width);
  PixelRule xyz_behind(xyz_path, "valid with z <= 0 (behind the camera)", r.width);
  PixelRule contrast_bad(Join(path, "contrast"), "not finite or outside [-1, 1]", r.width);
  PixelRule residual_bad(Join(path, "residual_px"), "negative or infinite (NaN: not computed)", r.width);
  std::vector<PixelRule> projector_finite_invalid, projector_not_finite_valid;
  for (const PatternAxis axis : r.coded_axes) {
    const std::string p = Join(path, "projector_px");
    projector_finite_invalid.emplace_back(p, "not NaN on axis " + ToString(axis) + " where the mask says invalid", r.width);
    projector_not_finite_valid.emplace_back(p, "not finite on axis " + ToString(axis) + " where the mask says valid",
                                            r.width);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t m = r.mask[i];
    const bool valid = (m & kRangeValid) != 0;
    if (m == 0) no_reason.Add(i);
    if (valid && m != kRangeValid) valid_and_reason.Add(i);
    if ((m & kRangeReserved) && minor <= 1) reserved.Add(i);
    if (maps) {
      const std::uint8_t e = r.estimate[i], why = r.reason[i];
      if (e >= kRangeEstimateCount) estimate_unknown.Add(i);
      if ((e == 0) == valid) estimate_valid.Add(i);
      if (why >= kRangeReasonCount) {
        reason_unknown.Add(i);
      } else if (valid) {
        const RangeReason reason = RangeReason(why);
        if (reason != RangeReason::kNone && reason != RangeReason::kFewEdges &&
            reason != RangeReason::kFitInconsistent && reason != RangeReason::kFailedNeighbours) {
          reason_valid.Add(i);
        }
      } else if (why == 0 || !(m & MaskBitOf(RangeReason(why)))) {
        reason_invalid.Add(i);
      }
    }
    const float* p = &r.xyz_mm[3 * i];
    const bool finite = std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
    const bool all_nan = std::isnan(p[0]) && std::isnan(p[1]) && std::isnan(p[2]);
    if (valid && !finite) xyz_not_finite_valid.Add(i);
    if (!valid && !all_nan) xyz_finite_invalid.Add(i);
    if (valid && finite && !(p[2] > 0)) xyz_behind.Add(i);
    for (std::size_t a = 0; a < r.coded_axes.size(); ++a) {
      const float c = r.projector_px[a][i];
      if (valid && !std::isfinite(c)) projector_not_finite_valid[a].Add(i);
      if (!valid && !std::isnan(c)) projector_finite_invalid[a].Add(i);
    }
    const float contrast = r.contrast[i];
    if (!(std::isfinite(contrast) && contrast >= -1.0f && contrast <= 1.0f)) contrast_bad.Add(i);
    const float residual = r.residual_px[i];
    if (!std::isnan(residual) && !(std::isfinite(residual) && residual >= 0.0f)) residual_bad.Add(i);
  }
  for (const PixelRule* rule : {&no_reason, &valid_and_reason, &reserved, &xyz_finite_invalid, &xyz_not_finite_valid,
                                &xyz_behind}) {
    rule->Report(sink);
  }
  for (std::size_t a = 0; a < r.coded_axes.size(); ++a) {
    projector_finite_invalid[a].Report(sink);
    projector_not_finite_valid[a].Report(sink);
  }
  contrast_bad.Report(sink);
  residual_bad.Report(sink);

  const std::uint16_t limit = std::uint16_t(r.full_scale());
  std::size_t above = 0, first_above = 0;
  for (std::size_t i = 0; i < r.texture.data.size(); ++i) {
    if (r.texture.data[i] > limit && above++ == 0) first_above = i;
  }
  if (above > 0) {
    const std::size_t pixel = first_above / std::size_t(r.texture_channels);
    sink.Fail(Join(path, "texture"), std::to_string(above) + " samples above " + std::to_string(limit) + " for bit_depth " +
                                         std::to_string(r.bit_depth) + ", first at row " +
                                         std::to_string(pixel / std::size_t(r.width)) + ", column " +
                                         std::to_string(pixel % std::size_t(r.width)));
  }

  const RangeMaskCounts actual = RangeMaskCounts::Of(r.mask);
  for (const MaskBitInfo& bit : kMaskBits) {
    if (r.counts.*bit.count != actual.*bit.count) {
      sink.Fail(path, std::string(bit.attribute) + " " + std::to_string(r.counts.*bit.count) + " but the mask has " +
                          std::to_string(actual.*bit.count) + " pixels with bit " + std::to_string(int(bit.bit)));
    }
  }
  // The estimate and reason maps last: they follow the mask.
  for (const PixelRule* rule : {&estimate_unknown, &estimate_valid, &reason_unknown, &reason_invalid, &reason_valid}) {
    rule->Report(sink);
  }
}

// ---- writing ---------------------------------------------------------------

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

// ---- reading ---------------------------------------------------------------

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
  hsize_t failed_row = 0;
  std::string why;
  switch (layout::ReadRowChunks(dataset->get(), memory_type, out, &failed_row, &why)) {
    case layout::RowChunkRead::kDone:
      return true;
    case layout::RowChunkRead::kFailed:
      Fail(dataset_path, "rows from " + std::to_string(failed_row) + ": " + layout::ChunkReadMessage(why));
      return false;
    case layout::RowChunkRead::kNotMine:
      break;
  }
  if (H5Dread(dataset->get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out) < 0) {
    Fail(dataset_path, layout::ChunkReadMessage(h5::ErrorStackText()));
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
  if (ok()) CheckHeader(*b, sink());
  if (pixels) {
    for (std::size_t i = 0; i < b->rangefinders.size(); ++i) {
      if (complete[i]) CheckPixels(b->rangefinders[i], *minor, sink());
    }
  }
  return true;
}

}  // namespace

void WriteRangeBundle(const std::string& path, const RangeBundle& bundle, const RangeWriterOptions& options) {
  std::string why;
  if (!options.Check(&why)) throw InputError("range writer: " + why);
  {
    // The caller built the bundle: a violation is polescan's own fault.
    ViolationSink sink(path, /*strict=*/false);
    CheckHeader(bundle, sink);
    if (sink.ok()) {
      for (const RangeImage& r : bundle.rangefinders) CheckPixels(r, /*minor=*/1, sink);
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
