#include "polescan/fuse/fuse.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <unordered_map>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

#include "polescan/range/range_fragments.h"
#include "polescan/fuse/sway.h"
#include "polescan/mesh/point_grid.h"
#include "polescan/rig/rig.h"
#include "polescan/util/error.h"
#include "polescan/util/timer.h"

namespace polescan {

bool FuseOptions::Check(std::string* why) const {
  if (normal_window_px < 1 || normal_window_px > 5 || min_neighbours < 3 ||
      min_neighbours > (2 * normal_window_px + 1) * (2 * normal_window_px + 1) - 1) {
    *why = "normal_window_px in 1..5 and min_neighbours in 3..(2w+1)^2-1";
    return false;
  }
  if (!(free_space_margin_mm >= 0) || fragment_max_px < 0 || !(fragment_support_mm > 0) ||
      !(fragment_min_support >= 0 && fragment_min_support <= 1) ||
      !(fragment_max_fraction >= 0 && fragment_max_fraction <= 1)) {
    *why = "free_space_margin_mm >= 0, fragment_max_px >= 0, fragment_support_mm > 0, fragment_min_support in [0, 1]";
    return false;
  }
  if (!(max_step_mm > 0) || !(max_incidence_deg > 0 && max_incidence_deg < 90) || !(merge_cell_mm > 0) ||
      !(contrast_full > 0) || !(distance_full_mm > 0)) {
    *why = "max_step_mm, merge_cell_mm, contrast_full, distance_full_mm > 0 and max_incidence_deg in (0, 90)";
    return false;
  }
  return true;
}

namespace {

struct ViewPoints {
  std::vector<Eigen::Vector3f> positions, normals;  // world frame
  std::vector<std::array<std::uint8_t, 3>> colors;
  std::vector<float> quality;
  std::vector<bool> sub_stripe;     // per point: a sub-stripe fit (RangeImage::IsSubStripe), not a code
  std::vector<int> fragment;        // per point: its fragment (depth-connected piece of the range image)
  std::vector<int> fragment_size;   // per fragment: pixels
};

// How much a point's estimate (range bundle 1.1) weighs in its quality:
// about the inverse variance against a fit's (a fit 0.1-0.3 stripes, a
// stripe code 0.3 of a stripe and a block of up to 4 stripes 1.2: every
// other view's fit wins over a code in the overlap merge).
double EstimateWeight(const RangeImage& image, std::size_t i) {
  if (image.estimate.empty()) return 1.0;
  switch (RangeEstimate(image.estimate[i])) {
    case RangeEstimate::kFineFit:
    case RangeEstimate::kWideFit: return 1.0;
    case RangeEstimate::kNoiseFit: return 0.5;
    case RangeEstimate::kStripeCode: return 0.1;
    case RangeEstimate::kBlockCode: return 0.03;
    case RangeEstimate::kNone: break;
  }
  return 0.0;
}

// One rangefinder's points: normals from the range image, quality, colour.
ViewPoints ViewCloud(const RangeImage& image, const Rigid3d& world_from_camera, const FuseOptions& o,
                     FuseViewReport* report) {
  ViewPoints out;
  const std::vector<int> fragments = LabelDepthFragments(image, float(o.max_step_mm), 0.0f, &out.fragment_size);
  const int w = image.width, h = image.height, r = o.normal_window_px;
  const double cos_max = std::cos(o.max_incidence_deg * M_PI / 180);
  const int shift = std::max(0, image.bit_depth - 8);
  const auto index = [w](int x, int y) { return std::size_t(y) * std::size_t(w) + std::size_t(x); };
  const auto point = [&image](std::size_t i) {
    return Eigen::Vector3d(image.xyz_mm[3 * i], image.xyz_mm[3 * i + 1], image.xyz_mm[3 * i + 2]);
  };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::size_t i = index(x, y);
      if (image.mask[i] != kRangeValid) continue;
      ++report->valid;
      const Eigen::Vector3d p = point(i);
      // The neighbours on the same surface, and their plane.
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
      int n = 0;
      for (int dy = -r; dy <= r; ++dy) {
        for (int dx = -r; dx <= r; ++dx) {
          const int xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
          const std::size_t j = index(xx, yy);
          if (image.mask[j] != kRangeValid) continue;
          const Eigen::Vector3d q = point(j);
          if (std::abs(q.z() - p.z()) > o.max_step_mm) continue;
          const Eigen::Vector3d d = q - p;  // relative: better conditioned
          mean += d;
          second += d * d.transpose();
          ++n;
        }
      }
      if (n - 1 < o.min_neighbours) {
        ++report->isolated;
        continue;
      }
      mean /= n;
      const Eigen::Matrix3d covariance = second / n - mean * mean.transpose();
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(covariance);
      Eigen::Vector3d normal = eigen.eigenvectors().col(0);
      const Eigen::Vector3d to_camera = -p.normalized();
      if (normal.dot(to_camera) < 0) normal = -normal;
      const double cos_incidence = normal.dot(to_camera);
      if (cos_incidence < cos_max) {
        ++report->grazing;
        continue;
      }
      const double distance = p.norm();
      const double quality = cos_incidence * std::min(1.0, double(image.contrast[i]) / o.contrast_full) *
                             std::min(1.0, std::pow(o.distance_full_mm / distance, 2)) * EstimateWeight(image, i);
      out.positions.push_back((world_from_camera * p).cast<float>());
      out.normals.push_back((world_from_camera.rotation * normal).cast<float>());
      std::array<std::uint8_t, 3> color{0, 0, 0};
      for (int c = 0; c < 3; ++c) {
        const int channel = image.texture_channels == 3 ? c : 0;
        color[std::size_t(c)] = std::uint8_t(std::min<int>(255, image.texture.at(y, x, channel) >> shift));
      }
      out.colors.push_back(color);
      out.quality.push_back(float(std::clamp(quality, 0.0, 1.0)));
      out.sub_stripe.push_back(image.IsSubStripe(i));
      out.fragment.push_back(fragments[i]);
    }
  }
  report->kept = std::int64_t(out.positions.size());
  return out;
}

// Whether rangefinder `image` (at world_from_camera) saw through `world`:
// every valid pixel of the 3 x 3 around the point's projection shows surface
// more than `margin` farther along its camera axis.
bool SeenThrough(const RangeImage& image, const Rigid3d& camera_from_world, const Eigen::Vector3d& world, double margin) {
  const Eigen::Vector3d p = camera_from_world * world;
  if (p.z() <= 0) return false;
  const Eigen::Vector2d pixel = image.camera.Project(p);
  if (!image.camera.Contains(pixel)) return false;
  const int u = int(std::lround(pixel.x())), v = int(std::lround(pixel.y()));
  int valid = 0;
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      const int x = u + dx, y = v + dy;
      if (x < 0 || y < 0 || x >= image.width || y >= image.height) return false;
      const std::size_t i = std::size_t(y) * std::size_t(image.width) + std::size_t(x);
      if (image.mask[i] != kRangeValid) continue;
      if (double(image.xyz_mm[3 * i + 2]) <= p.z() + margin) return false;
      ++valid;
    }
  }
  return valid >= 3;
}

// The axis direction nearest a normal (+-x, +-y, +-z): surfaces facing apart never merge.
int Facing(const Eigen::Vector3f& n) {
  int axis = 0;
  for (int k = 1; k < 3; ++k) {
    if (std::abs(n[k]) > std::abs(n[axis])) axis = k;
  }
  return 2 * axis + (n[axis] < 0 ? 1 : 0);
}

}  // namespace

PointCloud FuseRangeImages(const RangeBundle& range, const std::string& range_name, const CalibrationFile& calibration,
                           const std::string& calibration_name, const FuseOptions& o, FuseReport* report) {
  const Stopwatch stopwatch;
  std::string why;
  if (!o.Check(&why)) throw InputError("fuse options: " + why);
  if (range.rig_id != calibration.rig_id) {
    throw InputError(fmt::format("{}: rig_id \"{}\", but {}: rig_id \"{}\": a calibration of another rig", range_name,
                                 range.rig_id, calibration_name, calibration.rig_id));
  }
  if (range.rangefinders.size() > 255) throw InputError(range_name + ": more than 255 rangefinders");
  *report = FuseReport{};
  const std::size_t n = range.rangefinders.size();
  std::vector<ViewPoints> views(n);
  report->views.resize(n);
  int num_slots = 1;
  for (std::size_t k = 0; k < n; ++k) {
    const RangeImage& image = range.rangefinders[k];
    const int c = calibration.Find(image.id);
    if (c < 0) throw InputError(calibration_name + ": rangefinders: no rangefinder " + image.id + " (in " + range_name + ")");
    report->views[k].id = image.id;
    report->views[k].time_slot = image.time_slot;
    num_slots = std::max(num_slots, image.time_slot + 1);
  }
#pragma omp parallel for schedule(dynamic, 1)
  for (std::size_t k = 0; k < n; ++k) {
    const RangeImage& image = range.rangefinders[k];
    views[k] = ViewCloud(image, calibration.rangefinders[std::size_t(calibration.Find(image.id))].world_from_camera, o,
                         &report->views[k]);
  }
  // All points, in view order.
  std::vector<Eigen::Vector3f> positions, normals;
  std::vector<int> slot, view;
  for (std::size_t k = 0; k < n; ++k) {
    positions.insert(positions.end(), views[k].positions.begin(), views[k].positions.end());
    normals.insert(normals.end(), views[k].normals.begin(), views[k].normals.end());
    slot.insert(slot.end(), views[k].positions.size(), range.rangefinders[k].time_slot);
    view.insert(view.end(), views[k].positions.size(), int(k));
  }
  if (positions.empty()) throw InputError(range_name + ": no range point survives: nothing to fuse");
  std::vector<int> slot_of_view(n);
  for (std::size_t k = 0; k < n; ++k) slot_of_view[k] = range.rangefinders[k].time_slot;
  report->reference_slot = ReferenceTimeSlot(slot_of_view);
  report->slot_corrections.assign(std::size_t(num_slots), Rigid3d());
  report->slot_overlap_rms_mm.assign(std::size_t(num_slots), 0.0);
  if (o.align_slots && num_slots > 1) {
    const Stopwatch sway_stopwatch;
    // Aligned on the sub-stripe points only (codes carry a stripe's error).
    std::vector<Eigen::Vector3f> fit_positions, fit_normals;
    std::vector<int> fit_slot;
    for (std::size_t k = 0, i = 0; k < n; ++k) {
      for (std::size_t j = 0; j < views[k].positions.size(); ++j, ++i) {
        if (!views[k].sub_stripe[j]) continue;
        fit_positions.push_back(positions[i]);
        fit_normals.push_back(normals[i]);
        fit_slot.push_back(slot[i]);
      }
    }
    SlotAlignmentOptions alignment;
    alignment.reference_slot = report->reference_slot;
    const SlotAlignment a = AlignTimeSlots(fit_positions, fit_normals, fit_slot, num_slots, alignment);
    report->reference_slot = a.reference_slot;
    report->slot_corrections = a.corrected_from_measured;
    report->slot_overlap_rms_mm = a.overlap_rms_mm;
    for (std::size_t i = 0; i < positions.size(); ++i) {
      const Rigid3d& t = a.corrected_from_measured[std::size_t(slot[i])];
      positions[i] = (t * positions[i].cast<double>()).cast<float>();
      normals[i] = (t.rotation * normals[i].cast<double>()).cast<float>();
    }
    report->sway_seconds = sway_stopwatch.Seconds();
  }
  std::vector<bool> keep(positions.size(), true);
  // Small fragments no other rangefinder confirms.
  if (o.fragment_max_px > 0) {
    const PointGrid grid(positions, o.fragment_support_mm);
    const double r2 = o.fragment_support_mm * o.fragment_support_mm;
    std::size_t first = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const ViewPoints& v = views[k];
      const double small = std::min(double(o.fragment_max_px), o.fragment_max_fraction * double(v.positions.size()));
      std::vector<int> points_in(v.fragment_size.size(), 0), supported(v.fragment_size.size(), 0);
      for (std::size_t j = 0; j < v.positions.size(); ++j) {
        const int f = v.fragment[j];
        if (v.fragment_size[std::size_t(f)] >= small) continue;
        ++points_in[std::size_t(f)];
        const std::size_t i = first + j;
        bool found = false;
        grid.ForEachNear(positions[i], o.fragment_support_mm, [&](int q) {
          found = found ||
                  (view[std::size_t(q)] != int(k) && (positions[std::size_t(q)] - positions[i]).squaredNorm() <= r2);
        });
        supported[std::size_t(f)] += found;
      }
      for (std::size_t j = 0; j < v.positions.size(); ++j) {
        const std::size_t f = std::size_t(v.fragment[j]);
        if (v.fragment_size[f] >= small) continue;
        if (double(supported[f]) < o.fragment_min_support * double(points_in[f])) {
          keep[first + j] = false;
          ++report->views[k].unsupported;
        }
      }
      first += v.positions.size();
    }
  }
  // Free space: drop points another rangefinder saw through.
  if (o.free_space_margin_mm > 0) {
    std::vector<Rigid3d> camera_from_corrected(n);
    for (std::size_t k = 0; k < n; ++k) {
      const RangeImage& image = range.rangefinders[k];
      const Rigid3d& world_from_camera = calibration.rangefinders[std::size_t(calibration.Find(image.id))].world_from_camera;
      camera_from_corrected[k] =
          (report->slot_corrections[std::size_t(image.time_slot)] * world_from_camera).Inverse();
    }
    std::vector<std::uint8_t> through(positions.size(), 0);
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < positions.size(); ++i) {
      if (!keep[i]) continue;
      const Eigen::Vector3d w = positions[i].cast<double>();
      for (std::size_t k = 0; k < n; ++k) {
        if (int(k) == view[i]) continue;
        if (SeenThrough(range.rangefinders[k], camera_from_corrected[k], w, o.free_space_margin_mm)) {
          through[i] = 1;
          break;
        }
      }
    }
    for (std::size_t i = 0; i < positions.size(); ++i) {
      if (!through[i] || !keep[i]) continue;
      keep[i] = false;
      ++report->views[std::size_t(view[i])].seen_through;
    }
  }
  // Overlap merge: per (cell, facing), the view with the highest total quality keeps its points.
  if (o.merge_overlaps) {
    std::vector<float> quality;
    for (const ViewPoints& v : views) quality.insert(quality.end(), v.quality.begin(), v.quality.end());
    const double inverse = 1.0 / o.merge_cell_mm;
    const auto key = [&](std::size_t i) {
      const Eigen::Vector3f& p = positions[i];
      const std::int64_t x = std::int64_t(std::floor(p.x() * inverse)) + (1 << 18);
      const std::int64_t y = std::int64_t(std::floor(p.y() * inverse)) + (1 << 18);
      const std::int64_t z = std::int64_t(std::floor(p.z() * inverse)) + (1 << 18);
      return ((((x << 19) | y) << 19) | z) * 8 + Facing(normals[i]);  // 19 bits each: +-500 m at 2 mm
    };
    std::unordered_map<std::int64_t, std::map<int, double>> cells;  // per cell: view -> summed quality
    cells.reserve(positions.size());
    for (std::size_t i = 0; i < positions.size(); ++i) {
      if (keep[i]) cells[key(i)][view[i]] += quality[i];
    }
    std::unordered_map<std::int64_t, int> best;
    best.reserve(cells.size());
    for (const auto& [k, per_view] : cells) {
      int chosen = -1;
      double top = -1;
      for (const auto& [v, q] : per_view) {  // ascending view: ties go to the lower view
        if (q > top) {
          top = q;
          chosen = v;
        }
      }
      best[k] = chosen;
    }
    for (std::size_t i = 0; i < positions.size(); ++i) {
      if (keep[i] && best[key(i)] != view[i]) {
        keep[i] = false;
        ++report->views[std::size_t(view[i])].merged_away;
      }
    }
  }
  PointCloud cloud;
  cloud.Reserve(positions.size());
  std::size_t i = 0;
  for (std::size_t k = 0; k < n; ++k) {
    for (std::size_t j = 0; j < views[k].positions.size(); ++j, ++i) {
      if (!keep[i]) continue;
      cloud.Add(positions[i], normals[i], views[k].colors[j], std::uint8_t(k), views[k].quality[j]);
      ++report->views[k].output;
    }
  }
  if (cloud.empty()) throw InputError(range_name + ": every range point was dropped as an outlier: nothing to fuse");
  report->points = std::int64_t(cloud.size());
  report->seconds = stopwatch.Seconds();
  return cloud;
}

}  // namespace polescan
