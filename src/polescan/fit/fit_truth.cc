#include "polescan/fit/fit_truth.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "polescan/measure/landmarks_json.h"
#include "polescan/mesh/closest_point.h"
#include "polescan/mesh/point_grid.h"
#include "polescan/util/statistics.h"

namespace polescan {
namespace {

constexpr double kCapMm = 50;

FitDistance Summarise(std::vector<double> d) {
  FitDistance out;
  out.count = static_cast<long long>(d.size());
  if (d.empty()) return out;
  out.mean_mm = Mean(d);
  out.p99_mm = Percentile(d, 0.99);
  out.max_mm = *std::max_element(d.begin(), d.end());
  return out;
}

nlohmann::json DistanceJson(const FitDistance& d) {
  if (d.count == 0) return {{"count", 0}};
  return {{"count", d.count}, {"mean_mm", d.mean_mm}, {"p99_mm", d.p99_mm}, {"max_mm", d.max_mm}};
}

nlohmann::json Point(const Eigen::Vector3d& p) { return {p.x(), p.y(), p.z()}; }

}  // namespace

nlohmann::json FitFiguresJson(const FitResult& fit) {
  nlohmann::json regions = nlohmann::json::array();
  for (const RegionResidual& r : fit.regions) {
    regions.push_back({{"region", r.region}, {"vertices", r.vertices}, {"supported", r.supported}, {"rms_mm", r.rms_mm}});
  }
  int supported = 0;
  for (std::uint8_t s : fit.mesh.vertex_support) supported += s;
  return {{"vertices", fit.mesh.num_vertices()},
          {"supported_vertices", supported},
          {"stature_mm", fit.frame.stature_mm},
          {"stature_estimate_mm", fit.stature_estimate_mm},
          {"forward", Point(fit.frame.forward)},
          {"regions", regions},
          {"landmarks_mm", LandmarksToJson(fit.landmarks)}};
}

FitTruthReport CompareFitWithTruth(const FitResult& fit, const TriangleMesh& truth, const Landmarks& true_landmarks) {
  FitTruthReport report;
  const ClosestPointGrid grid(truth, 10.0);
  const TriangleMesh& m = fit.mesh;
  std::vector<double> captured, holes;
  std::vector<std::vector<double>> regions(kNumBodyParts);
  auto add = [&](const Eigen::Vector3d& p, bool supported, int region) {
    const double d = grid.Distance(p, kCapMm);
    if (supported) {
      captured.push_back(d);
      regions[std::size_t(region)].push_back(d);
    } else {
      holes.push_back(d);
    }
  };
  for (int v = 0; v < m.num_vertices(); ++v) {
    add(m.vertices[std::size_t(v)], m.vertex_support[std::size_t(v)] != 0, m.vertex_labels[std::size_t(v)]);
  }
  // Face centres too, so that the flat triangles between vertices count.
  for (const auto& f : m.faces) {
    const Eigen::Vector3d c = (m.vertices[std::size_t(f[0])] + m.vertices[std::size_t(f[1])] +
                               m.vertices[std::size_t(f[2])]) / 3.0;
    bool all = true;
    int region = kNumBodyParts;
    for (int v : f) {
      all = all && m.vertex_support[std::size_t(v)] != 0;
      region = std::min(region, int(m.vertex_labels[std::size_t(v)]));
    }
    add(c, all, region);
  }
  report.captured = Summarise(captured);
  report.holes = Summarise(holes);
  for (auto& r : regions) report.regions.push_back(Summarise(r));

  if (truth.vertex_labels.size() == truth.vertices.size() && !truth.vertices.empty()) {
    std::vector<Eigen::Vector3f> truth_f(truth.vertices.size());
    for (std::size_t v = 0; v < truth.vertices.size(); ++v) truth_f[v] = truth.vertices[v].cast<float>();
    const PointGrid truth_grid(truth_f, 10.0);
    for (int c = 0; c < kNumFeatureCurves; ++c) {
      const CurveRegions expected = FeatureCurveRegions()[std::size_t(c)];
      int on = 0, total = 0;
      for (int v = 0; v < m.num_vertices(); ++v) {
        if (!(m.vertex_curves[std::size_t(v)] >> c & 1u)) continue;
        ++total;
        const int nearest = truth_grid.Nearest(m.vertices[std::size_t(v)], kCapMm);
        if (nearest < 0) continue;
        const int label = truth.vertex_labels[std::size_t(nearest)];
        // The hip level runs through the buttocks, whose lower half the
        // generator labels as thigh (its part whose field is lowest there).
        const bool thigh_at_hip = c == kCurveHip && (label == kPartThighLeft || label == kPartThighRight);
        on += (label == expected.first || label == expected.second || thigh_at_hip) ? 1 : 0;
      }
      report.curves.push_back({FeatureCurveNames()[std::size_t(c)], total > 0 ? double(on) / total : 0.0});
    }
  }
  for (const auto& [name, p] : fit.landmarks) {
    const auto it = true_landmarks.find(name);
    if (it != true_landmarks.end()) report.landmarks.push_back({name, (p - it->second).norm()});
  }
  return report;
}

nlohmann::json FitTruthJson(const FitTruthReport& report) {
  nlohmann::json regions = nlohmann::json::array();
  for (std::size_t r = 0; r < report.regions.size(); ++r) {
    nlohmann::json row = DistanceJson(report.regions[r]);
    row["region"] = BodyPartNames()[r];
    regions.push_back(row);
  }
  nlohmann::json curves = nlohmann::json::array();
  for (const auto& c : report.curves) curves.push_back({{"curve", c.name}, {"on_its_regions", c.on_regions}});
  nlohmann::json landmarks = nlohmann::json::array();
  for (const auto& l : report.landmarks) landmarks.push_back({{"landmark", l.name}, {"error_mm", l.error_mm}});
  return {{"captured", DistanceJson(report.captured)}, {"holes", DistanceJson(report.holes)},
          {"regions", regions}, {"curves", curves}, {"landmarks", landmarks}};
}

void PrintFitTruth(const FitTruthReport& report, std::ostream& out) {
  auto line = [&](const std::string& what, const FitDistance& d) {
    if (d.count == 0) {
      out << fmt::format("  {:<18} (none)\n", what);
    } else {
      out << fmt::format("  {:<18} {:>8} {:>9.3f} {:>9.3f} {:>9.3f}\n", what, d.count, d.mean_mm, d.p99_mm, d.max_mm);
    }
  };
  out << "fit against the true surface (mm):      count      mean       p99       max\n";
  line("captured area", report.captured);
  line("holes", report.holes);
  for (std::size_t r = 0; r < report.regions.size(); ++r) line("  " + BodyPartNames()[r], report.regions[r]);
  if (!report.curves.empty()) {
    out << "curves on their true regions:";
    for (const auto& c : report.curves) out << fmt::format(" {} {:.0f}%;", c.name, 100 * c.on_regions);
    out << "\n";
  }
  if (!report.landmarks.empty()) {
    out << "landmark errors (mm):";
    for (const auto& l : report.landmarks) out << fmt::format(" {} {:.1f};", l.name, l.error_mm);
    out << "\n";
  }
}

}  // namespace polescan
