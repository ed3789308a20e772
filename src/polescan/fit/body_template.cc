#include "polescan/fit/body_template.h"

#include <algorithm>
#include <filesystem>
#include <set>
#include <unordered_map>
#include <utility>

#include "polescan/mesh/face_components.h"
#include "polescan/mesh/mesh_io.h"
#include "polescan/util/atomic_file.h"
#include "polescan/util/error.h"
#include "polescan/util/json.h"

namespace polescan {
namespace {

constexpr char kFormatName[] = "polescan-body-template";
constexpr char kFormatVersion[] = "1.0.0";

// For every undirected edge, the faces on it (two on a closed manifold).
std::unordered_map<std::uint64_t, std::vector<int>> EdgeFaces(const TriangleMesh& mesh) {
  std::unordered_map<std::uint64_t, std::vector<int>> edge_faces;
  edge_faces.reserve(mesh.faces.size() * 2);
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const auto& t = mesh.faces[std::size_t(f)];
    for (int k = 0; k < 3; ++k) edge_faces[EdgeKey(t[std::size_t(k)], t[std::size_t((k + 1) % 3)])].push_back(f);
  }
  return edge_faces;
}

// Checks one loop and returns the region labels met on each side of it: the
// labels of the non-curve vertices of the faces of each of the two components
// the loop's edges split the surface into, nearest the loop.
std::array<std::set<int>, 2> CheckLoop(const TriangleMesh& mesh,
                                       const std::unordered_map<std::uint64_t, std::vector<int>>& edge_faces,
                                       const std::vector<int>& loop, const std::string& what) {
  if (loop.size() < 3) throw InputError(what + ": fewer than 3 vertices");
  std::set<int> seen;
  std::set<std::uint64_t> cut;
  for (std::size_t i = 0; i < loop.size(); ++i) {
    const int a = loop[i], b = loop[(i + 1) % loop.size()];
    if (a < 0 || a >= mesh.num_vertices()) throw InputError(what + ": vertex " + std::to_string(a) + " out of range");
    if (!seen.insert(a).second) throw InputError(what + ": vertex " + std::to_string(a) + " twice (not a simple loop)");
    if (!edge_faces.count(EdgeKey(a, b))) {
      throw InputError(what + ": " + std::to_string(a) + "-" + std::to_string(b) + " is not a mesh edge");
    }
    cut.insert(EdgeKey(a, b));
  }
  int components = 0;
  const std::vector<int> component = FaceComponents(mesh, cut, &components);
  if (components != 2) {
    throw InputError(what + ": splits the surface into " + std::to_string(components) + " parts, not 2");
  }
  std::array<std::set<int>, 2> sides;
  for (std::uint64_t key : cut) {
    for (int f : edge_faces.at(key)) {
      for (int v : mesh.faces[std::size_t(f)]) {
        if (!seen.count(v)) sides[std::size_t(component[std::size_t(f)])].insert(mesh.vertex_labels[std::size_t(v)]);
      }
    }
  }
  return sides;
}

}  // namespace

const std::vector<std::string>& FeatureCurveNames() {
  static const std::vector<std::string> names = {
      "head_neck",     "neck_base",      "armscye_left",  "armscye_right", "elbow_left",
      "elbow_right",   "wrist_left",     "wrist_right",   "thigh_top_left", "thigh_top_right",
      "knee_left",     "knee_right",     "ankle_left",    "ankle_right",   "chest",
      "under_bust",    "waist",          "hip",           "thigh_left",    "thigh_right"};
  return names;
}

const std::array<CurveRegions, kNumFeatureCurves>& FeatureCurveRegions() {
  static const std::array<CurveRegions, kNumFeatureCurves> regions = {{
      {kPartHead, kPartNeck},
      {kPartNeck, kPartTorso},
      {kPartTorso, kPartUpperArmLeft},
      {kPartTorso, kPartUpperArmRight},
      {kPartUpperArmLeft, kPartForearmLeft},
      {kPartUpperArmRight, kPartForearmRight},
      {kPartForearmLeft, kPartHandLeft},
      {kPartForearmRight, kPartHandRight},
      {kPartTorso, kPartThighLeft},
      {kPartTorso, kPartThighRight},
      {kPartThighLeft, kPartShankLeft},
      {kPartThighRight, kPartShankRight},
      {kPartShankLeft, kPartFootLeft},
      {kPartShankRight, kPartFootRight},
      {kPartTorso, kPartTorso},
      {kPartTorso, kPartTorso},
      {kPartTorso, kPartTorso},
      {kPartTorso, kPartTorso},
      {kPartThighLeft, kPartThighLeft},
      {kPartThighRight, kPartThighRight},
  }};
  return regions;
}

void CheckBodyTemplate(const BodyTemplate& body_template, const std::string& what) {
  const TriangleMesh& mesh = body_template.mesh;
  const MeshTopology topology = AnalyzeTopology(mesh);
  if (!topology.IsClosedManifold() || topology.components != 1) {
    throw InputError(what + ": mesh: not one closed 2-manifold (" + topology.Describe() + ")");
  }
  const std::size_t n = mesh.vertices.size();
  if (mesh.vertex_labels.size() != n) throw InputError(what + ": label: missing (one region per vertex)");
  if (mesh.vertex_curves.size() != n) throw InputError(what + ": curves: missing (curve bits per vertex)");
  std::set<int> regions;
  for (std::size_t v = 0; v < n; ++v) {
    const int label = mesh.vertex_labels[v];
    if (label < 0 || label >= kNumBodyParts) {
      throw InputError(what + ": label: vertex " + std::to_string(v) + " has region " + std::to_string(label));
    }
    regions.insert(label);
    if (mesh.vertex_curves[v] >> kNumFeatureCurves) {
      throw InputError(what + ": curves: vertex " + std::to_string(v) + " has bits beyond curve 19");
    }
  }
  if (int(regions.size()) != kNumBodyParts) {
    throw InputError(what + ": label: " + std::to_string(regions.size()) + " regions, expected " +
                     std::to_string(kNumBodyParts));
  }
  const auto edge_faces = EdgeFaces(mesh);
  std::vector<std::uint32_t> bits(n, 0);
  for (int c = 0; c < kNumFeatureCurves; ++c) {
    const std::string curve = what + ": curve " + FeatureCurveNames()[std::size_t(c)];
    const std::array<std::set<int>, 2> sides = CheckLoop(mesh, edge_faces, body_template.curve_loops[std::size_t(c)], curve);
    for (int v : body_template.curve_loops[std::size_t(c)]) bits[std::size_t(v)] |= 1u << c;
    const CurveRegions expected = FeatureCurveRegions()[std::size_t(c)];
    // Each side of the loop, next to it, lies in one of the curve's regions,
    // and for a boundary the two sides lie in different ones.
    const std::set<int> lower = {expected.first}, upper = {expected.second};
    const bool ok = expected.first == expected.second
                        ? (sides[0] == lower && sides[1] == lower)
                        : ((sides[0] == lower && sides[1] == upper) || (sides[0] == upper && sides[1] == lower));
    if (!ok) {
      auto names = [](const std::set<int>& s) {
        std::string text;
        for (int r : s) text += (text.empty() ? "" : ",") + BodyPartNames()[std::size_t(r)];
        return text.empty() ? std::string("nothing") : text;
      };
      throw InputError(curve + ": lies between " + names(sides[0]) + " and " + names(sides[1]) + ", expected " +
                       BodyPartNames()[std::size_t(expected.first)] + " and " +
                       BodyPartNames()[std::size_t(expected.second)]);
    }
  }
  for (std::size_t v = 0; v < n; ++v) {
    if (bits[v] != mesh.vertex_curves[v]) {
      throw InputError(what + ": curves: vertex " + std::to_string(v) + " bits disagree with the curve loops");
    }
  }
}

std::vector<std::array<std::uint8_t, 3>> RegionFaceColours(const TriangleMesh& mesh) {
  static const std::array<std::uint8_t, 3> kRegionColours[kNumBodyParts] = {
      {230, 190, 160}, {200, 150, 120}, {120, 160, 210}, {240, 170, 90}, {240, 170, 90}, {250, 220, 110},
      {250, 220, 110}, {190, 130, 190}, {190, 130, 190}, {120, 190, 130}, {120, 190, 130}, {90, 170, 180},
      {90, 170, 180},  {170, 170, 170}, {170, 170, 170}};
  const bool curves = mesh.vertex_curves.size() == mesh.vertices.size();
  const bool support = mesh.vertex_support.size() == mesh.vertices.size();
  std::vector<std::array<std::uint8_t, 3>> colours;
  colours.reserve(mesh.faces.size());
  for (const auto& f : mesh.faces) {
    const auto bits = [&](int k) { return curves ? mesh.vertex_curves[std::size_t(f[std::size_t(k)])] : 0u; };
    if ((bits(0) & bits(1)) | (bits(1) & bits(2)) | (bits(2) & bits(0))) {
      colours.push_back({25, 25, 25});
      continue;
    }
    // The face's region: that of a vertex off the curves if any, else the lowest id.
    int region = kNumBodyParts - 1;
    for (int v : f) region = std::min(region, int(mesh.vertex_labels[std::size_t(v)]));
    for (int v : f) {
      if (!curves || mesh.vertex_curves[std::size_t(v)] == 0) region = mesh.vertex_labels[std::size_t(v)];
    }
    bool held = true;
    for (int v : f) held = held && (!support || mesh.vertex_support[std::size_t(v)] != 0);
    colours.push_back(held ? kRegionColours[std::clamp(region, 0, kNumBodyParts - 1)]
                           : std::array<std::uint8_t, 3>{110, 110, 110});
  }
  return colours;
}

std::string TemplateSidecarPath(const std::string& ply_path) {
  return std::filesystem::path(ply_path).replace_extension(".json").string();
}

BodyTemplate ReadBodyTemplate(const std::string& ply_path) {
  BodyTemplate result;
  result.mesh = ReadPly(ply_path);
  const std::string sidecar = TemplateSidecarPath(ply_path);
  const JsonDocument document = JsonDocument::Load(sidecar);
  const JsonField root = document.root();
  root.RejectUnknownKeys({"format_name", "format_version", "vertices", "faces", "regions", "curves", "landmark_vertices",
                          "source"});
  if (root["format_name"].String() != kFormatName) root["format_name"].Fail("expected \"" + std::string(kFormatName) + "\"");
  const std::string version = root["format_version"].String();
  if (version.rfind("1.", 0) != 0) root["format_version"].Fail("unsupported major version " + version);
  if (root["vertices"].Integer() != result.mesh.num_vertices() || root["faces"].Integer() != result.mesh.num_faces()) {
    root["vertices"].Fail("the sidecar does not describe " + ply_path);
  }
  const std::vector<JsonField> regions = root["regions"].Items();
  if (regions.size() != BodyPartNames().size()) root["regions"].Fail("expected the 15 region names");
  for (std::size_t r = 0; r < regions.size(); ++r) {
    if (regions[r].String() != BodyPartNames()[r]) regions[r].Fail("expected \"" + BodyPartNames()[r] + "\"");
  }
  const std::vector<JsonField> curves = root["curves"].Items();
  if (curves.size() != std::size_t(kNumFeatureCurves)) root["curves"].Fail("expected 20 curves");
  for (std::size_t c = 0; c < curves.size(); ++c) {
    curves[c].RejectUnknownKeys({"name", "bit", "regions", "loop"});
    if (curves[c]["name"].String() != FeatureCurveNames()[c]) {
      curves[c]["name"].Fail("expected \"" + FeatureCurveNames()[c] + "\"");
    }
    if (curves[c]["bit"].Integer() != std::int64_t(c)) curves[c]["bit"].Fail("expected " + std::to_string(c));
    const CurveRegions regions = FeatureCurveRegions()[c];
    const std::vector<JsonField> names = curves[c]["regions"].Items();
    if (names.size() != 2 || names[0].String() != BodyPartNames()[std::size_t(regions.first)] ||
        names[1].String() != BodyPartNames()[std::size_t(regions.second)]) {
      curves[c]["regions"].Fail("expected [\"" + BodyPartNames()[std::size_t(regions.first)] + "\", \"" +
                                BodyPartNames()[std::size_t(regions.second)] + "\"]");
    }
    for (const JsonField& v : curves[c]["loop"].Items()) {
      result.curve_loops[c].push_back(int(v.IntegerIn(0, result.mesh.num_vertices() - 1)));
    }
  }
  const JsonField landmarks = root["landmark_vertices"];
  for (const std::string& name : landmarks.Keys()) {
    result.landmark_vertices[name] = int(landmarks[name].IntegerIn(0, result.mesh.num_vertices() - 1));
  }
  result.source = root["source"].value();
  CheckBodyTemplate(result, ply_path);
  return result;
}

void WriteBodyTemplate(const std::string& ply_path, const BodyTemplate& body_template, const std::string& comment) {
  CheckBodyTemplate(body_template, ply_path);
  nlohmann::json curves = nlohmann::json::array();
  for (int c = 0; c < kNumFeatureCurves; ++c) {
    const CurveRegions regions = FeatureCurveRegions()[std::size_t(c)];
    curves.push_back({{"name", FeatureCurveNames()[std::size_t(c)]},
                      {"bit", c},
                      {"regions", {BodyPartNames()[std::size_t(regions.first)], BodyPartNames()[std::size_t(regions.second)]}},
                      {"loop", body_template.curve_loops[std::size_t(c)]}});
  }
  const nlohmann::json sidecar = {{"format_name", kFormatName},
                                  {"format_version", kFormatVersion},
                                  {"vertices", body_template.mesh.num_vertices()},
                                  {"faces", body_template.mesh.num_faces()},
                                  {"regions", BodyPartNames()},
                                  {"curves", curves},
                                  {"landmark_vertices", body_template.landmark_vertices},
                                  {"source", body_template.source}};
  WriteFileAtomically(TemplateSidecarPath(ply_path), sidecar.dump(1) + "\n");
  WritePly(ply_path, body_template.mesh, {true, comment});
}

}  // namespace polescan
