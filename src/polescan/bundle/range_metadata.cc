// Range bundles in memory (range_bundle.h) and their rules (range_check.h).
#include <algorithm>
#include <cmath>
#include <set>

#include "polescan/bundle/range_bundle.h"
#include "polescan/bundle/internal/range_check.h"
#include "polescan/bundle/internal/shared_layout.h"
#include "polescan/rig/rig.h"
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
    CopyRangefinderOptics(rf, &image);
    image.nominal_world_from_camera = rf.nominal_world_from_camera;
    for (const AxisCoding& axis : rf.sequence.axes) image.coded_axes.push_back(axis.axis);
    image.bit_depth = rf.bit_depth;
    image.texture_channels = rf.texture_channels;
    image.AllocatePixels();
    b.rangefinders.push_back(std::move(image));
  }
  return b;
}

namespace {

using layout::Join;

bool IsLowerHex64(const std::string& text) {
  if (text.size() != 64) return false;
  for (const char c : text) {
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  }
  return true;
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

}  // namespace

void CheckRangeHeader(const RangeBundle& b, ViolationSink& sink) {
  if (!IsUtcIso8601(b.created_utc)) sink.Fail("/", "created_utc \"" + b.created_utc + "\" is not ISO 8601 UTC");
  if (b.writer.empty()) sink.Fail("/", "writer is empty");
  if (b.subject_id.empty()) sink.Fail("/", "subject_id is empty");
  if (b.session_id.empty()) sink.Fail("/", "session_id is empty");
  if (b.rig_id.empty()) sink.Fail("/", "rig_id is empty");
  if (b.source_capture.empty()) sink.Fail("/", "source_capture is empty");
  if (!IsLowerHex64(b.source_capture_sha256)) {
    sink.Fail("/", "source_capture_sha256 \"" + b.source_capture_sha256 + "\" is not 64 lowercase hex digits");
  }
  CheckRangefinderCount(b.rangefinders.size(), sink);
  std::set<std::string> ids;
  for (const RangeImage& r : b.rangefinders) {
    if (!CheckRangefinderId(r.id, &ids, sink)) continue;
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

void CheckRangePixels(const RangeImage& r, int minor, ViolationSink& sink) {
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

}  // namespace polescan
