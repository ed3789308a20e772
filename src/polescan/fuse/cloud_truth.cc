#include "polescan/fuse/cloud_truth.h"

#include <algorithm>
#include <filesystem>
#include <cmath>

#include <nlohmann/json.hpp>

#include "polescan/body/body_parts.h"
#include "polescan/mesh/closest_point.h"
#include "polescan/mesh/mesh_io.h"
#include "polescan/mesh/point_grid.h"
#include "polescan/rig/calibration.h"
#include "polescan/util/error.h"
#include "polescan/util/json.h"
#include "polescan/util/random.h"
#include "polescan/util/statistics.h"

namespace polescan {

bool CloudTruthOptions::Check(std::string* why) const {
  if (!(coverage_mm > 0 && sample_area_mm2 > 0 && max_distance_mm > 0 && seam_radius_mm > 0)) {
    *why = "cloud truth options must be positive";
    return false;
  }
  return true;
}

CloudTruthReport CompareCloudWithTruth(const PointCloud& cloud, const TriangleMesh& surface, const CloudTruthOptions& o) {
  std::string why;
  if (!o.Check(&why)) throw InputError(why);
  CloudTruthReport r;
  r.points = std::int64_t(cloud.size());
  // Point to surface.
  const ClosestPointGrid grid(surface, 10.0);
  std::vector<double> d(cloud.size());
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    MeshPoint m;
    d[i] = grid.Closest(cloud.positions[i].cast<double>(), o.max_distance_mm, &m) ? m.distance : o.max_distance_mm;
  }
  for (std::size_t i = 0; i < d.size(); ++i) {
    const double x = d[i];
    r.max_mm = std::max(r.max_mm, x);
    r.over_5mm += x > 5;
    if (x > 5 && !cloud.views.empty()) {
      const std::size_t v = cloud.views[i];
      if (r.over_5mm_per_view.size() <= v) r.over_5mm_per_view.resize(v + 1, 0);
      ++r.over_5mm_per_view[v];
    }
  }
  if (!d.empty()) {
    r.mean_mm = Mean(d);
    r.rms_mm = RootMeanSquare(d);
    r.p99_mm = Percentile(d, 0.99);
  }
  // Coverage of the true surface by deterministic area-weighted samples.
  const PointGrid points(cloud.positions, o.coverage_mm);
  Random random(SeedFrom("cloud-truth-coverage"));
  const bool labelled = int(surface.vertex_labels.size()) == surface.num_vertices() && surface.num_vertices() > 0;
  std::vector<std::int64_t> part_samples(kNumBodyParts, 0), part_covered(kNumBodyParts, 0);
  const bool zoned = surface.vertex_zones.size() == surface.vertices.size() && surface.num_vertices() > 0;
  static const std::pair<const char*, std::uint8_t> kZones[] = {
      {"chin (submental)", kZoneSubmental}, {"armpits (axillary)", kZoneAxillary}, {"groin", kZoneGroin}};
  std::int64_t zone_samples[3] = {0, 0, 0}, zone_covered[3] = {0, 0, 0};
  std::int64_t covered = 0;
  double carry = 0;
  const double r2 = o.coverage_mm * o.coverage_mm;
  for (int f = 0; f < surface.num_faces(); ++f) {
    carry += surface.FaceArea(f) / o.sample_area_mm2;
    const int count = int(carry);
    carry -= count;
    const auto& t = surface.faces[std::size_t(f)];
    const Eigen::Vector3d a = surface.vertices[std::size_t(t[0])], b = surface.vertices[std::size_t(t[1])],
                          c = surface.vertices[std::size_t(t[2])];
    bool in_zone[3] = {false, false, false};
    if (zoned) {
      for (int z = 0; z < 3; ++z) {
        int n = 0;
        for (int k = 0; k < 3; ++k) n += (surface.vertex_zones[std::size_t(t[std::size_t(k)])] & kZones[z].second) ? 1 : 0;
        in_zone[z] = n >= 2;
      }
    }
    for (int k = 0; k < count; ++k) {
      double u = random.Uniform01(), v = random.Uniform01();
      if (u + v > 1) {
        u = 1 - u;
        v = 1 - v;
      }
      const Eigen::Vector3f s = (a + u * (b - a) + v * (c - a)).cast<float>();
      bool hit = false;
      points.ForEachNear(s, o.coverage_mm,
                         [&](int i) { hit = hit || (cloud.positions[std::size_t(i)] - s).squaredNorm() <= r2; });
      ++r.samples;
      covered += hit;
      for (int z = 0; z < 3; ++z) {
        if (!in_zone[z]) continue;
        ++zone_samples[z];
        zone_covered[z] += hit;
      }
      if (labelled) {
        const int part = surface.vertex_labels[std::size_t(t[0])];
        if (part >= 0 && part < kNumBodyParts) {
          ++part_samples[std::size_t(part)];
          part_covered[std::size_t(part)] += hit;
        }
      }
    }
  }
  r.coverage = r.samples ? double(covered) / double(r.samples) : 0;
  if (labelled) {
    for (int p = 0; p < kNumBodyParts; ++p) {
      if (part_samples[std::size_t(p)] == 0) continue;
      r.parts.push_back({BodyPartNames()[std::size_t(p)], part_samples[std::size_t(p)],
                         double(part_covered[std::size_t(p)]) / double(part_samples[std::size_t(p)])});
    }
  }
  for (int z = 0; z < 3 && zoned; ++z) {
    r.zones.push_back({kZones[z].first, zone_samples[z],
                       zone_samples[z] ? double(zone_covered[z]) / double(zone_samples[z]) : 0.0});
  }
  // Seams: offsets along the normal to the nearest point of another view.
  if (!cloud.normals.empty() && !cloud.views.empty()) {
    const PointGrid seam(cloud.positions, o.seam_radius_mm);
    std::vector<double> offsets;
    const double s2 = o.seam_radius_mm * o.seam_radius_mm;
    for (std::size_t i = 0; i < cloud.size(); i += 4) {
      const Eigen::Vector3f& p = cloud.positions[i];
      const Eigen::Vector3f& n = cloud.normals[i];
      double best = 1e30, offset = 0;
      seam.ForEachNear(p, o.seam_radius_mm, [&](int j) {
        if (cloud.views[std::size_t(j)] == cloud.views[i] || cloud.normals[std::size_t(j)].dot(n) < 0.5f) return;
        const Eigen::Vector3f q = cloud.positions[std::size_t(j)] - p;
        const double along = q.dot(n);
        const double sideways2 = q.squaredNorm() - along * along;
        if (sideways2 <= s2 && sideways2 < best) {
          best = sideways2;
          offset = std::abs(along);
        }
      });
      if (best < 1e30) offsets.push_back(offset);
    }
    r.seam_pairs = std::int64_t(offsets.size());
    r.seam_median_mm = Percentile(offsets, 0.5);
    r.seam_p95_mm = Percentile(offsets, 0.95);
  }
  return r;
}

int RecordedReferenceSlot(const std::string& ply_path) {
  for (const std::string& comment : ReadPlyComments(ply_path)) {
    for (const char* prefix : {"polescan ", "provenance "}) {
      if (comment.rfind(prefix, 0) != 0) continue;
      const nlohmann::json j = nlohmann::json::parse(comment.substr(std::string(prefix).size()), nullptr, false);
      if (j.is_object() && j.contains("frame") && j["frame"].contains("reference_slot") &&
          j["frame"]["reference_slot"].is_number_integer()) {
        return j["frame"]["reference_slot"].get<int>();
      }
    }
  }
  return -1;
}

void CheckTruthFolder(const std::string& truth_dir) {
  for (const char* file : {"subject.ply", "truth.json"}) {
    if (!std::filesystem::is_regular_file(std::filesystem::path(truth_dir) / file)) {
      throw InputError(truth_dir + ": no " + file + " (not a truth folder of polescan-acquire)");
    }
  }
}

TriangleMesh TrueSurfaceFor(const std::string& truth_dir, const std::string& ply_path, int slot) {
  CheckTruthFolder(truth_dir);
  if (slot < 0) {
    throw InputError::At(ply_path, "header", "records no frame.reference_slot (not written by polescan-fuse or "
                                             "polescan-poisson-mesh): give the true surface as a .ply or .obj instead");
  }
  return TrueSurfaceAtSlot(truth_dir, slot);
}

TriangleMesh TrueSurfaceAtSlot(const std::string& truth_dir, int slot) {
  TriangleMesh mesh = ReadMesh((std::filesystem::path(truth_dir) / "subject.ply").string());
  mesh.Transform(TrueWorldFromSubjectAtSlot(truth_dir, slot));
  return mesh;
}

Rigid3d TrueWorldFromSubjectAtSlot(const std::string& truth_dir, int slot) {
  const JsonDocument doc = JsonDocument::Load((std::filesystem::path(truth_dir) / "truth.json").string());
  const JsonField root = doc.root();
  Rigid3d world_from_subject;  // the identity
  if (root.Has("sway")) {
    for (const JsonField& s : root["sway"]["slots"].Items()) {
      if (s["slot"].Integer() == slot) world_from_subject = RigidFromJson(s["poses"].At(0)["world_from_subject"]);
    }
  }
  return world_from_subject;
}

}  // namespace polescan
