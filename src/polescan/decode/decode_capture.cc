#include "polescan/decode/decode_capture.h"

#include <algorithm>
#include <cmath>
#include <future>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include "polescan/bundle/capture_bundle.h"
#include "polescan/decode/decode_options_json.h"
#include "polescan/range/range_fragments.h"
#include "polescan/geometry/triangulation.h"
#include "polescan/util/error.h"
#include "polescan/util/sha256.h"
#include "polescan/util/version.h"
#include "polescan/util/timer.h"

namespace polescan {

bool DecodeOptions::Check(std::string* why) const {
  if (!space_code.Check(why)) return false;
  auto fail = [&](const char* text) {
    if (why) *why = text;
    return false;
  };
  if (!(scan_distance_mm > 0)) return fail("scan_distance_mm must be > 0");
  if (!(min_depth_mm > 0 && max_depth_mm > min_depth_mm)) return fail("need 0 < min_depth_mm < max_depth_mm");
  if (!(max_ray_gap_mm > 0)) return fail("max_ray_gap_mm must be > 0");
  if (!(foreign_code_tolerance_mm >= 0)) return fail("foreign_code_tolerance_mm must be >= 0");
  if (floating_fragment_max_px < 0 || !(floating_jump_mm > 0)) {
    return fail("floating_fragment_max_px must be >= 0 and floating_jump_mm > 0");
  }
  return true;
}

void TriangulateRangeImage(const SpaceCodeResult& decoded, const DecodeOptions& options, RangeImage* image,
                           RangefinderDecodeSummary* summary) {
  const int width = image->width, height = image->height;
  if (decoded.width != width || decoded.height != height) throw InternalError("triangulate: sizes disagree");
  const std::size_t axes = image->coded_axes.size();
  const int u_axis = image->AxisIndex(PatternAxis::kU), v_axis = image->AxisIndex(PatternAxis::kV);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  image->contrast = decoded.contrast;
  // Per row: ray gaps (two axes) and rejections, gathered in row order.
  std::vector<std::vector<float>> row_gaps(static_cast<std::size_t>(height));
  std::vector<std::int64_t> row_rejected(static_cast<std::size_t>(height), 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, height, 8), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v != rows.end(); ++v) {
      for (int u = 0; u < width; ++u) {
        const std::size_t i = std::size_t(v) * std::size_t(width) + std::size_t(u);
        std::uint8_t mask = decoded.mask[i];
        std::uint8_t estimate = decoded.estimate[i], reason = decoded.reason[i];
        std::optional<Eigen::Vector3d> point;
        if (mask == kRangeValid) {
          const Eigen::Vector3d ray = image->camera.PixelToRay(Eigen::Vector2d(u, v));
          if (axes == 1) {
            const bool is_u = image->coded_axes[0] == PatternAxis::kU;
            const LightPlane plane = ProjectorLightPlane(image->projector.lens, image->camera_from_projector, is_u,
                                                         decoded.coordinate[0][i]);
            point = IntersectRayPlane(ray, plane);
          } else {
            double gap = 0;
            point = TriangulateRays(ray, image->projector.lens, image->camera_from_projector,
                                    Eigen::Vector2d(decoded.coordinate[std::size_t(u_axis)][i],
                                                    decoded.coordinate[std::size_t(v_axis)][i]),
                                    &gap);
            if (point) row_gaps[std::size_t(v)].push_back(float(gap));
            if (point && gap > options.max_ray_gap_mm) point.reset();
          }
          if (!point || !(point->z() >= options.min_depth_mm && point->z() <= options.max_depth_mm)) {
            mask = kRangeInconsistent;
            estimate = std::uint8_t(RangeEstimate::kNone);
            reason = std::uint8_t(RangeReason::kTriangulation);
            point.reset();
            ++row_rejected[std::size_t(v)];
          }
        }
        float* xyz = image->xyz_mm.data() + 3 * i;
        if (point) {
          xyz[0] = float(point->x());
          xyz[1] = float(point->y());
          xyz[2] = float(point->z());
        } else {
          xyz[0] = xyz[1] = xyz[2] = nan;
        }
        for (std::size_t a = 0; a < axes; ++a) image->projector_px[a][i] = point ? decoded.coordinate[a][i] : nan;
        // One residual per pixel: the largest of the axes'.
        float residual = nan;
        if (point) {
          residual = 0;
          for (std::size_t a = 0; a < axes; ++a) residual = std::max(residual, decoded.residual_px[a][i]);
        }
        image->residual_px[i] = residual;
        image->mask[i] = mask;
        image->estimate[i] = estimate;
        image->reason[i] = reason;
      }
    }
  });
  image->UpdateCounts();
  if (summary) {
    summary->decoded = decoded.valid_pixels;
    summary->not_triangulated = 0;
    std::vector<float> gaps;
    for (int v = 0; v < height; ++v) {
      summary->not_triangulated += row_rejected[std::size_t(v)];
      gaps.insert(gaps.end(), row_gaps[std::size_t(v)].begin(), row_gaps[std::size_t(v)].end());
    }
    if (!gaps.empty()) {
      std::nth_element(gaps.begin(), gaps.begin() + std::ptrdiff_t(gaps.size() / 2), gaps.end());
      summary->median_ray_gap_mm = gaps[gaps.size() / 2];
    }
  }
}

namespace {

// Whether `image`'s camera measured surface within `tolerance_mm` (along its
// axis) at `point_in_camera` (3 x 3 pixels around its projection).
bool MeasuredBy(const RangeImage& image, const Eigen::Vector3d& point_in_camera, double tolerance_mm) {
  if (point_in_camera.z() <= 0) return false;
  const Eigen::Vector2d q = image.camera.Project(point_in_camera);
  if (!image.camera.Contains(q)) return false;
  const int qx = int(std::lround(q.x())), qy = int(std::lround(q.y()));
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      const int x = qx + dx, y = qy + dy;
      if (x < 0 || y < 0 || x >= image.width || y >= image.height) continue;
      const std::size_t j = std::size_t(y) * std::size_t(image.width) + std::size_t(x);
      if (image.mask[j] == kRangeValid && std::abs(double(image.xyz_mm[3 * j + 2]) - point_in_camera.z()) <= tolerance_mm) {
        return true;
      }
    }
  }
  return false;
}

// Whether any rangefinder but `self` measured surface at `point_in_world`.
bool MeasuredByAnother(const RangeBundle& range, std::size_t self, const std::vector<Rigid3d>& camera_from_world,
                       const Eigen::Vector3d& point_in_world, double tolerance_mm) {
  for (std::size_t u = 0; u < range.rangefinders.size(); ++u) {
    if (u != self && MeasuredBy(range.rangefinders[u], camera_from_world[u] * point_in_world, tolerance_mm)) return true;
  }
  return false;
}

}  // namespace

std::int64_t MaskFloatingFragments(RangeImage* image, int max_px, double jump_mm) {
  if (max_px <= 0) return 0;
  const int w = image->width, h = image->height;
  const std::size_t n = image->num_pixels();
  const auto z = [image](std::size_t i) { return image->xyz_mm[3 * i + 2]; };
  // The view's near surface: the 5th percentile of its depths, for fragments with nothing valid around them.
  std::vector<float> depths;
  for (std::size_t i = 0; i < n; ++i) {
    if (image->mask[i] == kRangeValid) depths.push_back(z(i));
  }
  if (depths.empty()) return 0;
  std::nth_element(depths.begin(), depths.begin() + std::ptrdiff_t(depths.size() / 20), depths.end());
  const float near_surface = depths[depths.size() / 20];
  // The fragments: loose steps (max(30 mm, 3% of the depth)), so that a floating patch seen at a steep
  // angle, noisy, does not fall apart into pieces that surround each other.
  std::vector<int> sizes;
  const std::vector<int> label = LabelDepthFragments(*image, 30.0f, 0.03f, &sizes);
  std::vector<std::vector<std::size_t>> members(sizes.size());
  for (std::size_t i = 0; i < n; ++i) {
    if (label[i] >= 0 && sizes[std::size_t(label[i])] < max_px) members[std::size_t(label[i])].push_back(i);
  }
  std::vector<float> inside, around;
  std::vector<std::uint8_t> in_ring(n, 0);
  std::int64_t masked = 0;
  for (std::size_t id = 0; id < members.size(); ++id) {
    if (members[id].empty()) continue;
    // Its surroundings: valid pixels within 3 px, not in it.
    inside.clear();
    around.clear();
    for (std::size_t i : members[id]) {
      inside.push_back(z(i));
      const int x = int(i % std::size_t(w)), y = int(i / std::size_t(w));
      for (int dy = -3; dy <= 3; ++dy) {
        for (int dx = -3; dx <= 3; ++dx) {
          const int xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
          const std::size_t j = std::size_t(yy) * std::size_t(w) + std::size_t(xx);
          if (image->mask[j] != kRangeValid || label[j] == int(id) || in_ring[j]) continue;
          in_ring[j] = 1;
          around.push_back(z(j));
        }
      }
    }
    for (std::size_t i : members[id]) {
      const int x = int(i % std::size_t(w)), y = int(i / std::size_t(w));
      for (int dy = -3; dy <= 3; ++dy) {
        for (int dx = -3; dx <= 3; ++dx) {
          const int xx = x + dx, yy = y + dy;
          if (xx >= 0 && yy >= 0 && xx < w && yy < h) in_ring[std::size_t(yy) * std::size_t(w) + std::size_t(xx)] = 0;
        }
      }
    }
    std::nth_element(inside.begin(), inside.begin() + std::ptrdiff_t(inside.size() / 2), inside.end());
    const float depth = inside[inside.size() / 2];
    // Around it: surface behind it, in front of it, or at its own depth (more
    // of the same floating patch, cut off by masked pixels: not evidence).
    std::size_t behind = 0, in_front = 0;
    for (float d : around) {
      behind += d >= depth + jump_mm;
      in_front += d <= depth - jump_mm;
    }
    if (behind + in_front >= 8) {
      if (behind < 2 * in_front || behind < 8) continue;  // not in front of what surrounds it
    } else if (near_surface - depth < jump_mm) {
      continue;  // an island with no other surface around it, not in front of the view's surface
    }
    for (std::size_t i : members[id]) {
      image->MaskPixel(i, RangeReason::kFloatingFragment);
      ++masked;
    }
  }
  image->UpdateCounts();
  return masked;
}

std::vector<std::int64_t> MaskForeignCodes(RangeBundle* range, double tolerance_mm) {
  const std::size_t views = range->rangefinders.size();
  std::vector<std::int64_t> masked(views, 0);
  if (tolerance_mm <= 0) return masked;
  std::vector<Rigid3d> camera_from_world(views);
  for (std::size_t v = 0; v < views; ++v) camera_from_world[v] = range->rangefinders[v].nominal_world_from_camera.Inverse();
  std::vector<std::vector<std::size_t>> foreign(views);
  tbb::parallel_for(std::size_t(0), views, [&](std::size_t v) {
    const RangeImage& image = range->rangefinders[v];
    if (image.coded_axes.size() != 1) return;
    const bool is_u = image.coded_axes[0] == PatternAxis::kU;
    for (std::size_t f = 0; f < views; ++f) {
      const RangeImage& mate = range->rangefinders[f];
      if (f == v || mate.time_slot != image.time_slot || mate.coded_axes != image.coded_axes) continue;
      // The mate's projector seen from this camera, at the nominal poses.
      const Rigid3d this_from_mate_projector =
          camera_from_world[v] * mate.nominal_world_from_camera * mate.camera_from_projector;
      const Rigid3d mate_camera_from_this = camera_from_world[f] * image.nominal_world_from_camera;
      const int size = is_u ? mate.projector.lens.width : mate.projector.lens.height;
      // Light planes at whole projector pixels, interpolated between.
      std::vector<LightPlane> planes(std::size_t(size) + 1);
      for (int c = 0; c <= size; ++c) {
        planes[std::size_t(c)] = ProjectorLightPlane(mate.projector.lens, this_from_mate_projector, is_u, double(c));
      }
      for (std::size_t i = 0; i < image.num_pixels(); ++i) {
        if (image.mask[i] != kRangeValid) continue;
        const double coordinate = image.projector_px[0][i];
        if (!(coordinate >= 0 && coordinate < size)) continue;
        const int c0 = int(coordinate);
        const double a = coordinate - c0;
        LightPlane plane;
        plane.normal = ((1 - a) * planes[std::size_t(c0)].normal + a * planes[std::size_t(c0) + 1].normal);
        plane.offset = (1 - a) * planes[std::size_t(c0)].offset + a * planes[std::size_t(c0) + 1].offset;
        const Eigen::Vector3d ray(image.xyz_mm[3 * i], image.xyz_mm[3 * i + 1], image.xyz_mm[3 * i + 2]);
        const std::optional<Eigen::Vector3d> as_mate = IntersectRayPlane(ray, plane);
        if (!as_mate) continue;
        // Both readings at the same place (slot-mates whose light planes of a
        // code coincide, as at one mount height): the point is right either way.
        if ((*as_mate - ray).norm() <= tolerance_mm) continue;
        // Foreign: the mate's reading is on surface the mate's camera
        // measured, and the own reading is on surface no other camera
        // measured (a correct point is usually seen by another view; a
        // foreign code's point floats where nothing is).
        const bool measured = MeasuredBy(mate, mate_camera_from_this * *as_mate, tolerance_mm) &&
                              !MeasuredByAnother(*range, v, camera_from_world, image.nominal_world_from_camera * ray,
                                                 tolerance_mm);
        if (measured) foreign[v].push_back(i);
      }
    }
  });
  for (std::size_t v = 0; v < views; ++v) {
    RangeImage& image = range->rangefinders[v];
    std::sort(foreign[v].begin(), foreign[v].end());
    foreign[v].erase(std::unique(foreign[v].begin(), foreign[v].end()), foreign[v].end());
    for (std::size_t i : foreign[v]) image.MaskPixel(i, RangeReason::kForeignCode);
    masked[v] = std::int64_t(foreign[v].size());
    image.UpdateCounts();
  }
  return masked;
}

RangeBundle DecodeCapture(const std::string& capture_path, const DecodeOptions& options, DecodeSummary* summary) {
  std::string why;
  if (!options.Check(&why)) throw InputError("decode options: " + why);
  const Stopwatch stopwatch;
  const CaptureReader capture(capture_path);
  // The capture's digest on a thread of its own while the views are read: a
  // second pass over the file that took as long as reading a quarter of the
  // views. (On one worker thread, as --threads 1 asks, it runs at the end.)
  const bool spare_thread = tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism) > 1;
  std::future<std::string> digest = std::async(spare_thread ? std::launch::async : std::launch::deferred,
                                               [&capture_path] { return Sha256OfFile(capture_path); });
  Provenance provenance = Provenance::ForTool("polescan-decode");
  provenance.options = ToJson(options);
  provenance.options["space_code"]["foreign_projectors"] = "per view: whether another rangefinder shares its time slot";
  provenance.inputs.push_back({"capture", capture_path, ""});
  RangeBundle range = MakeRangeBundleHeader(capture.metadata(), capture_path, "", VersionLine("decode"), provenance);
  DecodeSummary local;
  SpaceCodeResult decoded;  // reused from view to view (same outputs, no fresh allocation)
  for (int r = 0; r < capture.num_rangefinders(); ++r) {
    const RangefinderCapture& rf = capture.rangefinder(r);
    RangeImage& image = range.rangefinders[std::size_t(r)];
    RangefinderDecodeSummary s;
    s.id = rf.id;
    s.pixels = std::int64_t(image.num_pixels());
    std::vector<ScanGeometry> scan;
    for (const AxisCoding& axis : rf.sequence.axes) {
      scan.push_back(ScanGeometryFor(rf.camera, rf.projector.lens, rf.camera_from_projector, axis.axis,
                                     options.scan_distance_mm));
    }
    const double full_scale = double((1 << rf.bit_depth) - 1);
    // Foreign light needs another projector firing in the view's time slot.
    SpaceCodeOptions space_code = options.space_code;
    space_code.foreign_projectors = false;
    for (const RangefinderCapture& other : capture.metadata().rangefinders) {
      if (other.id != rf.id && other.time_slot == rf.time_slot) space_code.foreign_projectors = true;
    }
    Stopwatch step;
    if (rf.pixel_type() == PixelType::kUint8) {
      const std::vector<std::uint8_t> stack = capture.ReadStack<std::uint8_t>(r);
      s.read_s = step.Seconds();
      step.Restart();
      DecodeSpaceCodeInto(stack.data(), rf.camera.width, rf.camera.height, rf.sequence, full_scale, scan,
                          space_code, &decoded);
    } else {
      const std::vector<std::uint16_t> stack = capture.ReadStack<std::uint16_t>(r);
      s.read_s = step.Seconds();
      step.Restart();
      DecodeSpaceCodeInto(stack.data(), rf.camera.width, rf.camera.height, rf.sequence, full_scale, scan,
                          space_code, &decoded);
    }
    s.decode_s = step.Seconds();
    s.noise = decoded.noise;
    step.Restart();
    TriangulateRangeImage(decoded, options, &image, &s);
    s.floating = MaskFloatingFragments(&image, options.floating_fragment_max_px, options.floating_jump_mm);
    s.triangulate_s = step.Seconds();
    const ImageU16 texture = capture.ReadTexture<std::uint16_t>(r);
    image.texture = texture;
    local.rangefinders.push_back(s);
  }
  range.source_capture_sha256 = digest.get();
  range.provenance.inputs.back().sha256 = range.source_capture_sha256;
  // Foreign codes need every view decoded; the mask is decided from the
  // unmasked images (each view's test reads the others as decoded).
  const Stopwatch foreign_stopwatch;
  const std::vector<std::int64_t> foreign = MaskForeignCodes(&range, options.foreign_code_tolerance_mm);
  local.foreign_code_s = foreign_stopwatch.Seconds();
  // The summary's counts, after every mask is final.
  for (std::size_t r = 0; r < range.rangefinders.size(); ++r) {
    const RangefinderDecodeSummary& s = local.rangefinders[r];
    if (s.decoded > 0 && 2 * s.not_triangulated > s.decoded) local.calibration_mismatch.push_back(s.id);
    local.rangefinders[r].foreign_codes = foreign[r];
    local.rangefinders[r].counts = range.rangefinders[r].counts;
    local.rangefinders[r].reasons = RangeReasonTable::Of(range.rangefinders[r]);
    local.reasons.Add(local.rangefinders[r].reasons);
    local.valid_points += range.rangefinders[r].counts.valid;
    if (range.rangefinders[r].counts.valid == 0 && local.rangefinders[r].decoded == 0) {
      local.empty_rangefinders.push_back(range.rangefinders[r].id);
    }
  }
  local.total_s = stopwatch.Seconds();
  if (summary) *summary = local;
  return range;
}

}  // namespace polescan
