#include "polescan/simulate/plan.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <numeric>
#include <sstream>

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "polescan/simulate/mesh_views.h"
#include "polescan/simulate/ray_scene.h"
#include "polescan/util/atomic_file.h"
#include "polescan/util/error.h"

namespace polescan {

bool PlanOptions::Check(std::string* why) const {
  if (!(sample_spacing_mm > 0 && max_view_angle_deg > 0 && max_view_angle_deg < 90 && max_incidence_deg > 0 &&
        max_incidence_deg < 90 && conflict_area_mm2 >= 0 && floor_contact_mm >= 0)) {
    if (why) *why = "plan: sample_spacing_mm > 0, angles in (0, 90), conflict_area_mm2 and floor_contact_mm >= 0";
    return false;
  }
  return true;
}

namespace {

struct AreaSamples {
  std::vector<Eigen::Vector3d> points, normals;
  std::vector<double> areas;
  std::vector<int> faces;
};

// Area-stratified samples: walking the faces in order, one sample falls in
// every spacing^2 of accumulated area (at the point of the face where the
// accumulated area crosses its mark), each standing for spacing^2 of surface.
// Deterministic, and as dense as asked whatever the mesh's triangle size.
AreaSamples SampleSurface(const TriangleMesh& mesh, double spacing) {
  AreaSamples s;
  const double cell = spacing * spacing;
  double carried = 0.5 * cell;  // the first mark at half a cell
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const double area = mesh.FaceArea(f);
    if (area <= 0) continue;
    const auto& face = mesh.faces[std::size_t(f)];
    const Eigen::Vector3d a = mesh.vertices[std::size_t(face[0])], b = mesh.vertices[std::size_t(face[1])],
                          c = mesh.vertices[std::size_t(face[2])];
    const Eigen::Vector3d n = mesh.FaceNormal(f);
    double position = carried;  // area into this face where the next mark lies
    int k = 0;
    while (position < area) {
      // A low-discrepancy point of the triangle for the k-th mark inside it.
      const double r1 = std::fmod(0.5 + k * 0.7548776662466927, 1.0), r2 = std::fmod(0.5 + k * 0.5698402909980532, 1.0);
      const double su = std::sqrt(r1);
      s.points.push_back((1 - su) * a + su * (1 - r2) * b + su * r2 * c);
      s.normals.push_back(n);
      s.areas.push_back(cell);
      s.faces.push_back(f);
      position += cell;
      ++k;
    }
    carried = position - area;
  }
  return s;
}

struct Device {
  Rigid3d world_from_device;
  Rigid3d device_from_world;
  CameraModel lens;
};

// Assigns n nodes to at most k slots minimising the summed pair cost of nodes
// sharing a slot (branch and bound; slot labels in order of first use).
std::vector<int> BestSchedule(const std::vector<std::vector<double>>& pair, int k, double* best_cost) {
  const int n = int(pair.size());
  std::vector<int> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  // Most conflicted first: prunes early.
  std::vector<double> weight(std::size_t(n), 0);
  for (int i = 0; i < n; ++i) weight[std::size_t(i)] = std::accumulate(pair[std::size_t(i)].begin(), pair[std::size_t(i)].end(), 0.0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return weight[std::size_t(a)] > weight[std::size_t(b)]; });
  std::vector<int> slot(static_cast<std::size_t>(n), -1), best;
  *best_cost = std::numeric_limits<double>::infinity();
  long long visited = 0;
  std::function<void(int, int, double)> search = [&](int depth, int used, double cost) {
    if (cost >= *best_cost || ++visited > 20000000) return;
    if (depth == n) {
      *best_cost = cost;
      best = slot;
      return;
    }
    const int node = order[std::size_t(depth)];
    for (int s = 0; s < std::min(k, used + 1); ++s) {
      double added = 0;
      for (int d = 0; d < depth; ++d) {
        const int other = order[std::size_t(d)];
        if (slot[std::size_t(other)] == s) added += pair[std::size_t(node)][std::size_t(other)];
      }
      slot[std::size_t(node)] = s;
      search(depth + 1, std::max(used, s + 1), cost + added);
      slot[std::size_t(node)] = -1;
      if (cost == 0 && added == 0 && *best_cost == 0) return;
    }
  };
  search(0, 0, 0.0);
  return best;
}

// What every device sees of every sample: sees[s * num_devices + d] for
// camera r at d = 2r and its projector at 2r + 1, and each camera's pixel
// density at the samples it measures.
struct SampleVisibility {
  int num_rangefinders = 0;
  std::size_t num_devices = 0;
  std::vector<std::uint8_t> sees;
  std::vector<float> pixels_per_area;  // [sample * num_rangefinders + r], pixels per mm^2
};

SampleVisibility SeeSamples(const Rig& rig, const std::vector<Rigid3d>& world_from_camera, const RayScene& scene,
                            const AreaSamples& samples, const PlanOptions& options) {
  const int n = int(rig.rangefinders.size());
  std::vector<Device> devices;  // camera r at 2r, projector r at 2r + 1
  for (int r = 0; r < n; ++r) {
    const Rangefinder& rf = rig.rangefinders[std::size_t(r)];
    const Rigid3d camera = world_from_camera[std::size_t(r)];
    const Rigid3d projector = camera * rf.camera_from_projector;
    devices.push_back({camera, camera.Inverse(), rf.camera});
    devices.push_back({projector, projector.Inverse(), rf.projector.lens});
  }
  const std::size_t num_samples = samples.points.size(), num_devices = devices.size();
  const double cos_view = std::cos(options.max_view_angle_deg * M_PI / 180);
  const double cos_incidence = std::cos(options.max_incidence_deg * M_PI / 180);
  SampleVisibility visibility;
  visibility.num_rangefinders = n;
  visibility.num_devices = num_devices;
  std::vector<std::uint8_t>& sees = visibility.sees;
  std::vector<float>& pixels_per_area = visibility.pixels_per_area;  // camera pixel density at a sample
  sees.assign(num_samples * num_devices, 0);
  pixels_per_area.assign(num_samples * std::size_t(n), 0.0f);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, num_samples, 256), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t s = range.begin(); s != range.end(); ++s) {
      const Eigen::Vector3d& p = samples.points[s];
      const Eigen::Vector3d& normal = samples.normals[s];
      for (std::size_t d = 0; d < num_devices; ++d) {
        const Device& device = devices[d];
        const Eigen::Vector3d q = device.device_from_world * p;
        if (q.z() <= 0 || !device.lens.Contains(device.lens.Project(q))) continue;
        const Eigen::Vector3d to_device = device.world_from_device.translation - p;
        const double distance = to_device.norm();
        const double cos_limit = d % 2 == 0 ? cos_view : cos_incidence;
        if (normal.dot(to_device) < cos_limit * distance) continue;
        if (scene.Occluded(p + 0.2 * normal, to_device, 1e-4, 1.0 - 1e-4)) continue;
        sees[s * num_devices + d] = 1;
        if (d % 2 == 0) {
          // Pixels per mm^2: the patch's solid angle (cos(view) / distance^2)
          // over a pixel's (cos^3(off-axis) / (fx fy)).
          const double cos_view = normal.dot(to_device) / distance;
          const double cos_axis = q.z() / distance;
          pixels_per_area[s * std::size_t(n) + d / 2] = float(device.lens.fx * device.lens.fy * cos_view /
                                                              (distance * distance * cos_axis * cos_axis * cos_axis));
        }
      }
    }
  });
  return visibility;
}

// Per sample how many rangefinders measure it (camera and own projector),
// with the report's measured areas, expected points and overlaps.
std::vector<int> CountMeasurements(const AreaSamples& samples, const SampleVisibility& visibility, PlanReport* out) {
  PlanReport& report = *out;
  const int n = visibility.num_rangefinders;
  const std::size_t num_samples = samples.points.size(), num_devices = visibility.num_devices;
  const std::vector<std::uint8_t>& sees = visibility.sees;
  const std::vector<float>& pixels_per_area = visibility.pixels_per_area;
  report.measured_area_mm2.assign(std::size_t(n), 0);
  report.expected_points.assign(std::size_t(n), 0);
  report.overlap_mm2.assign(std::size_t(n), std::vector<double>(std::size_t(n), 0));
  std::vector<int> sample_count(num_samples, 0);
  for (std::size_t s = 0; s < num_samples; ++s) {
    const std::uint8_t* row = &sees[s * num_devices];
    for (int j = 0; j < n; ++j) {
      if (!(row[2 * j] && row[2 * j + 1])) continue;
      ++sample_count[s];
      report.measured_area_mm2[std::size_t(j)] += samples.areas[s];
      report.expected_points[std::size_t(j)] += samples.areas[s] * pixels_per_area[s * std::size_t(n) + std::size_t(j)];
      for (int i = 0; i < n; ++i) {
        if (i != j && row[2 * i + 1]) report.overlap_mm2[std::size_t(i)][std::size_t(j)] += samples.areas[s];
      }
    }
  }
  return sample_count;
}

// Per face: the count of most of its sampled area; faces without a sample
// (smaller than a sample's share) take their neighbours' count.
std::vector<int> FaceCoverage(const TriangleMesh& body, const AreaSamples& samples, const std::vector<int>& sample_count) {
  const std::size_t num_samples = samples.points.size();
  std::vector<int> coverage(std::size_t(body.num_faces()), -1);
  std::vector<double> face_area(std::size_t(body.num_faces()), 0), face_sum(std::size_t(body.num_faces()), 0);
  for (std::size_t s = 0; s < num_samples; ++s) {
    face_area[std::size_t(samples.faces[s])] += samples.areas[s];
    face_sum[std::size_t(samples.faces[s])] += samples.areas[s] * sample_count[s];
  }
  for (int f = 0; f < body.num_faces(); ++f) {
    if (face_area[std::size_t(f)] > 0) coverage[std::size_t(f)] = int(std::lround(face_sum[std::size_t(f)] / face_area[std::size_t(f)]));
  }
  std::vector<int> vertex_value(body.vertices.size(), -1);
  for (int pass = 0; pass < 64; ++pass) {
    for (int f = 0; f < body.num_faces(); ++f) {
      if (coverage[std::size_t(f)] < 0) continue;
      for (int k = 0; k < 3; ++k) vertex_value[std::size_t(body.faces[std::size_t(f)][k])] = coverage[std::size_t(f)];
    }
    bool missing = false;
    for (int f = 0; f < body.num_faces(); ++f) {
      int& value = coverage[std::size_t(f)];
      if (value >= 0) continue;
      for (int k = 0; k < 3 && value < 0; ++k) value = vertex_value[std::size_t(body.faces[std::size_t(f)][k])];
      missing |= value < 0;
    }
    if (!missing) break;
  }
  for (int& value : coverage) value = std::max(value, 0);
  return coverage;
}

// The report's coverage rows (the whole body, each zone, each body part) and
// the floor contact left out of them.
void CoverageRows(const TriangleMesh& body, const std::vector<std::uint8_t>& vertex_zones,
                  const std::vector<ZoneName>& zones, const std::vector<std::string>& part_names,
                  const AreaSamples& samples, const std::vector<int>& sample_count, const PlanOptions& options,
                  PlanReport* out) {
  PlanReport& report = *out;
  const std::size_t num_samples = samples.points.size();
  // The whole body, then each zone (a face belongs to a zone when two of its vertices do).
  auto face_in_zone = [&](int f, std::uint8_t bit) {
    if (vertex_zones.empty()) return false;
    const auto& face = body.faces[std::size_t(f)];
    int count = 0;
    for (int k = 0; k < 3; ++k) count += (vertex_zones[std::size_t(face[k])] & bit) ? 1 : 0;
    return count >= 2;
  };
  std::vector<CoverageRow> rows = {{"whole body", 0, 0, 0, true}};
  for (const ZoneName& z : zones) rows.push_back({z.name, 0, 0, 0, !vertex_zones.empty()});
  auto on_floor = [&](std::size_t s) {
    return samples.points[s].z() < options.floor_contact_mm && samples.normals[s].z() < -0.5;
  };
  for (std::size_t s = 0; s < num_samples; ++s) {
    const double a = samples.areas[s];
    if (on_floor(s)) {
      report.floor_contact_area_mm2 += a;
      continue;
    }
    for (std::size_t r = 0; r < rows.size(); ++r) {
      if (r > 0 && !face_in_zone(samples.faces[s], zones[r - 1].bit)) continue;
      rows[r].area_mm2 += a;
      if (sample_count[s] >= 1) rows[r].seen_by_1 += a;
      if (sample_count[s] >= 2) rows[r].seen_by_2 += a;
    }
  }
  for (CoverageRow& row : rows) {
    if (row.area_mm2 > 0) {
      row.seen_by_1 /= row.area_mm2;
      row.seen_by_2 /= row.area_mm2;
    }
  }
  report.coverage = rows;
  if (!part_names.empty() && body.vertex_labels.size() == body.vertices.size()) {
    std::vector<CoverageRow> parts(part_names.size());
    for (std::size_t k = 0; k < parts.size(); ++k) parts[k].name = part_names[k];
    for (std::size_t s = 0; s < num_samples; ++s) {
      if (on_floor(s)) continue;
      const int label = body.vertex_labels[std::size_t(body.faces[std::size_t(samples.faces[s])][0])];
      if (label < 0 || std::size_t(label) >= parts.size()) continue;
      CoverageRow& row = parts[std::size_t(label)];
      row.area_mm2 += samples.areas[s];
      if (sample_count[s] >= 1) row.seen_by_1 += samples.areas[s];
      if (sample_count[s] >= 2) row.seen_by_2 += samples.areas[s];
    }
    for (CoverageRow& row : parts) {
      if (row.area_mm2 > 0) {
        row.seen_by_1 /= row.area_mm2;
        row.seen_by_2 /= row.area_mm2;
      }
    }
    report.parts = parts;
  }
}

// Time slots: the conflict graph's fewest colours, then the least interference
// with fewer; and the interference of the rig's own schedule.
void PlanTimeSlots(const Rig& rig, const AreaSamples& samples, const SampleVisibility& visibility,
                   const std::vector<int>& sample_count, const PlanOptions& options, PlanReport* out) {
  PlanReport& report = *out;
  const int n = visibility.num_rangefinders;
  const std::size_t num_samples = samples.points.size(), num_devices = visibility.num_devices;
  const std::vector<std::uint8_t>& sees = visibility.sees;
  std::vector<std::vector<double>> pair(std::size_t(n), std::vector<double>(std::size_t(n), 0));
  std::vector<std::vector<double>> conflict(std::size_t(n), std::vector<double>(std::size_t(n), 0));
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (i == j) continue;
      pair[std::size_t(i)][std::size_t(j)] = report.overlap_mm2[std::size_t(i)][std::size_t(j)] + report.overlap_mm2[std::size_t(j)][std::size_t(i)];
      conflict[std::size_t(i)][std::size_t(j)] = pair[std::size_t(i)][std::size_t(j)] > options.conflict_area_mm2 ? 1.0 : 0.0;
    }
  }
  const double frame_time = rig.sequence.num_frames() * rig.timing.frame_period_s;
  // The surface a schedule can interfere over at most: measured by a camera
  // and lit by two projectors or more (each sample's area once).
  for (std::size_t s = 0; s < num_samples; ++s) {
    const std::uint8_t* row = &sees[s * num_devices];
    int projectors = 0;
    for (int i = 0; i < n; ++i) projectors += row[2 * i + 1];
    if (sample_count[s] >= 1 && projectors >= 2) report.multiply_lit_mm2 += samples.areas[s];
  }
  // The measured surface a camera sees under another projector of its slot,
  // each sample's area once however many cameras and projectors meet there.
  auto interfered_area = [&](const std::vector<int>& slot_of) {
    double area = 0;
    for (std::size_t s = 0; s < num_samples; ++s) {
      const std::uint8_t* row = &sees[s * num_devices];
      bool interfered = false;
      for (int j = 0; j < n && !interfered; ++j) {
        if (!(row[2 * j] && row[2 * j + 1])) continue;
        for (int i = 0; i < n && !interfered; ++i) {
          interfered = i != j && row[2 * i + 1] && slot_of[std::size_t(i)] == slot_of[std::size_t(j)];
        }
      }
      if (interfered) area += samples.areas[s];
    }
    return area;
  };
  auto make_schedule = [&](std::vector<int> slot_of) {
    SlotSchedule s;
    s.slot_of = std::move(slot_of);
    s.num_slots = s.slot_of.empty() ? 0 : *std::max_element(s.slot_of.begin(), s.slot_of.end()) + 1;
    s.interference_mm2 = s.slot_of.empty() ? 0 : interfered_area(s.slot_of);
    s.interference_fraction = report.multiply_lit_mm2 > 0 ? s.interference_mm2 / report.multiply_lit_mm2 : 0;
    s.capture_duration_s = s.num_slots * frame_time + std::max(0, s.num_slots - 1) * rig.timing.slot_gap_s;
    return s;
  };
  for (int k = 1; k <= n && options.plan_slots; ++k) {
    double cost = 0;
    const std::vector<int> slots = BestSchedule(conflict, k, &cost);
    if (!slots.empty() && cost == 0) {
      report.min_slots = k;
      // Among interference-free schedules, the least total overlap below the conflict threshold.
      double residual = 0;
      std::vector<std::vector<double>> residual_pair = pair;
      for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) {
          if (conflict[std::size_t(i)][std::size_t(j)] > 0) residual_pair[std::size_t(i)][std::size_t(j)] = 1e12;
        }
      }
      const std::vector<int> refined = BestSchedule(residual_pair, k, &residual);
      report.best = make_schedule(residual < 1e12 && !refined.empty() ? refined : slots);
      break;
    }
  }
  for (int k = report.min_slots - 1; k >= 1 && options.plan_slots; --k) {
    double cost = 0;
    report.fewer.push_back(make_schedule(BestSchedule(pair, k, &cost)));
  }
  std::vector<int> own;
  for (const Rangefinder& rf : rig.rangefinders) own.push_back(rf.time_slot);
  report.rig_schedule = make_schedule(own);
}

}  // namespace

PlanReport PlanRig(const Rig& rig, const std::vector<Rigid3d>& world_from_camera, const TriangleMesh& body,
                   const std::vector<std::uint8_t>& vertex_zones, const std::vector<ZoneName>& zones,
                   const PlanOptions& options, const std::vector<std::string>& part_names) {
  std::string why;
  if (!options.Check(&why)) throw InputError(why);
  if (world_from_camera.size() != rig.rangefinders.size()) throw InternalError("PlanRig: one pose per rangefinder");
  const RayScene scene(body);
  const AreaSamples samples = SampleSurface(body, options.sample_spacing_mm);
  const SampleVisibility visibility = SeeSamples(rig, world_from_camera, scene, samples, options);

  PlanReport report;
  const std::vector<int> sample_count = CountMeasurements(samples, visibility, &report);
  for (double points : report.expected_points) report.total_expected_points += points;
  report.face_coverage = FaceCoverage(body, samples, sample_count);
  CoverageRows(body, vertex_zones, zones, part_names, samples, sample_count, options, &report);
  PlanTimeSlots(rig, samples, visibility, sample_count, options, &report);
  return report;
}

std::string PlanReport::Report(const Rig& rig) const {
  std::ostringstream out;
  out << fmt::format("coverage of the body surface (measured = seen by the camera and lit by its own projector); "
                     "{:.0f} cm^2 of soles on the floor left out\n", floor_contact_area_mm2 / 100);
  out << fmt::format("  {:<22} {:>10} {:>9} {:>9}\n", "region", "area cm^2", ">= 1", ">= 2");
  for (const CoverageRow& row : coverage) {
    if (!row.known) {
      out << fmt::format("  {:<22} {:>10}\n", row.name, "unknown (not found on this body)");
    } else if (row.area_mm2 <= 0) {
      out << fmt::format("  {:<22} {:>10}\n", row.name, "none (no surface)");
    } else {
      out << fmt::format("  {:<22} {:>10.1f} {:>8.2f}% {:>8.2f}%\n", row.name, row.area_mm2 / 100, 100 * row.seen_by_1,
                         100 * row.seen_by_2);
    }
  }
  if (!parts.empty()) {
    out << "  by body part:";
    for (const CoverageRow& row : parts) {
      if (row.area_mm2 > 0) out << fmt::format(" {} {:.1f}% ({:.0f} cm^2 unmeasured);", row.name, 100 * row.seen_by_1, row.area_mm2 * (1 - row.seen_by_1) / 100);
    }
    out << "\n";
  }
  out << fmt::format("per rangefinder: measured area cm^2 / expected range points (in all {:.2f} million)\n ",
                     total_expected_points / 1e6);
  for (std::size_t r = 0; r < measured_area_mm2.size(); ++r) {
    out << fmt::format(" {}:{:.0f}/{:.0f}k", rig.rangefinders[r].id, measured_area_mm2[r] / 100, expected_points[r] / 1000);
  }
  out << "\n";
  auto schedule_text = [&](const SlotSchedule& s) {
    std::string text;
    for (int slot = 0; slot < s.num_slots; ++slot) {
      text += " [";
      bool first = true;
      for (std::size_t r = 0; r < s.slot_of.size(); ++r) {
        if (s.slot_of[r] != slot) continue;
        text += (first ? "" : " ") + rig.rangefinders[r].id;
        first = false;
      }
      text += "]";
    }
    return text;
  };
  // Interference as area, and as a share of the surface lit by more than one
  // projector (a schedule cannot interfere anywhere else, so never above 100%).
  auto interference_text = [&](const SlotSchedule& s) {
    if (multiply_lit_mm2 <= 0) return fmt::format("{:.1f} cm^2 (no surface is lit by two projectors)", s.interference_mm2 / 100);
    return fmt::format("{:.1f} cm^2, {:.2f}% of the {:.0f} cm^2 lit by two projectors or more", s.interference_mm2 / 100,
                       100 * s.interference_fraction, multiply_lit_mm2 / 100);
  };
  if (min_slots > 0) {
    out << fmt::format("time slots: fewest interference-free: {} (capture {:.2f} s):{}\n", min_slots,
                       best.capture_duration_s, schedule_text(best));
  } else {
    out << "time slots: not searched (--coverage-only)\n";
  }
  for (const SlotSchedule& s : fewer) {
    out << fmt::format("  with {} slot{} (capture {:.2f} s) the least interference is {}:{}\n", s.num_slots,
                       s.num_slots == 1 ? "" : "s", s.capture_duration_s, interference_text(s), schedule_text(s));
  }
  out << fmt::format("  the rig's own {} slot{} (capture {:.2f} s): interference {}\n", rig_schedule.num_slots,
                     rig_schedule.num_slots == 1 ? "" : "s", rig_schedule.capture_duration_s,
                     interference_text(rig_schedule));
  return out.str();
}

void WriteCoverageImage(const std::string& path, const TriangleMesh& body, const std::vector<int>& face_coverage,
                        double pixel_mm) {
  std::vector<Rgb> colours(face_coverage.size());
  for (std::size_t f = 0; f < face_coverage.size(); ++f) {
    const int count = face_coverage[f];
    colours[f] = count == 0 ? Rgb{220, 40, 40} : count == 1 ? Rgb{250, 180, 40} : Rgb{60, 180, 60};
  }
  WriteMeshViewsPng(path, body, colours, pixel_mm);
}

}  // namespace polescan
