// Test and benchmark data of the surface stage (not a polescan tool):
//
//   surface_data cloud (--body male|female | --ellipsoid A B C) --points N [--noise-mm S] [--seed K]
//                [--arms DEG] [--legs DEG] [--yaw DEG] [--no-holes] --out CLOUD.ply [--truth TRUE.ply]
//       an oriented cloud sampled from the median body (with the soles and
//       armpits left out, as a rig leaves them) or an ellipsoid, and the true
//       surface; the body's pose: arms and legs from the vertical (format/body.md),
//       and a turn about the vertical
//   surface_data accuracy MESH.ply --truth TRUE.ply --cloud CLOUD.ply [--captured-mm R]
//       one JSON line: distances mesh -> truth and truth -> mesh over the captured area, and the mesh's topology
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "polescan/body/body_generator.h"
#include "polescan/mesh/mesh_io.h"
#include "polescan/mesh/primitives.h"
#include "polescan/surface/mesh_accuracy.h"
#include "polescan/surface/sample_cloud.h"
#include "polescan/util/error.h"

namespace {

nlohmann::json Statistics(const polescan::DistanceStatistics& s) {
  return {{"count", s.count}, {"mean_mm", s.mean_mm}, {"p99_mm", s.p99_mm}, {"max_mm", s.max_mm}};
}

}  // namespace

int main(int argc, char** argv) {
  using namespace polescan;
  try {
    if (argc < 2) throw InputError("usage: surface_data cloud ... | accuracy MESH.ply ... (see the source)");
    const std::string command = argv[1];
    std::map<std::string, std::vector<std::string>> args;
    std::vector<std::string> positional;
    for (int i = 2; i < argc; ++i) {
      const std::string a = argv[i];
      if (a.rfind("--", 0) != 0) {
        positional.push_back(a);
        continue;
      }
      const int values = a == "--ellipsoid" ? 3 : (a == "--no-holes" ? 0 : 1);
      if (i + values >= argc) throw InputError(a + ": missing value");
      std::vector<std::string>& v = args[a];
      for (int k = 0; k < values; ++k) v.push_back(argv[++i]);
    }
    auto get = [&](const std::string& name, const std::string& fallback) {
      return args.count(name) ? args[name][0] : fallback;
    };
    if (command == "cloud") {
      const std::string out = get("--out", "");
      Require(!out.empty(), "--out is required");
      CloudSampling sampling;
      sampling.points = std::atoll(get("--points", "100000").c_str());
      sampling.noise_mm = std::atof(get("--noise-mm", "0.25").c_str());
      sampling.seed = std::strtoull(get("--seed", "1").c_str(), nullptr, 10);
      TriangleMesh truth;
      PointCloud cloud;
      if (args.count("--ellipsoid")) {
        const auto& e = args["--ellipsoid"];
        truth = MakeEllipsoid(std::atof(e[0].c_str()), std::atof(e[1].c_str()), std::atof(e[2].c_str()),
                              Eigen::Vector3d::Zero(), 200, 400);
        cloud = SampleOrientedCloud(truth, sampling);
      } else {
        const std::string sex = get("--body", "male");
        BodyParameters parameters = MedianBody(SexFromString(sex, "--body"));
        parameters.arm_abduction_deg = std::atof(get("--arms", "40").c_str());
        parameters.leg_spread_deg = std::atof(get("--legs", "8").c_str());
        const GeneratedBody body = GenerateBody(parameters);
        truth = body.mesh;
        const double yaw = std::atof(get("--yaw", "0").c_str()) * M_PI / 180;
        const Eigen::Matrix3d turn = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
        for (Eigen::Vector3d& v : truth.vertices) v = turn * v;
        cloud = SampleOrientedCloud(truth, sampling, args.count("--no-holes") ? std::vector<char>() : UnseenBodyFaces(body.mesh, body.zones));
      }
      WriteCloudPly(out, cloud, "surface_data test cloud");
      const std::string truth_path = get("--truth", "");
      if (!truth_path.empty()) WritePly(truth_path, truth);
      std::cout << cloud.size() << " points -> " << out << "\n";
      return 0;
    }
    if (command == "accuracy") {
      Require(positional.size() == 1, "accuracy: one MESH.ply expected");
      AccuracyOptions options;
      options.captured_mm = std::atof(get("--captured-mm", "3").c_str());
      const TriangleMesh mesh = ReadPly(positional[0]);
      const SurfaceAccuracy a = CompareWithTruth(mesh, ReadPly(get("--truth", "")), ReadCloudPly(get("--cloud", "")), options);
      const MeshTopology t = AnalyzeTopology(mesh);
      std::cout << nlohmann::json{{"mesh_to_truth", Statistics(a.mesh_to_truth)},
                                  {"truth_to_mesh", Statistics(a.truth_to_mesh)},
                                  {"captured_fraction", a.captured_fraction},
                                  {"vertices", mesh.num_vertices()},
                                  {"faces", mesh.num_faces()},
                                  {"closed_manifold", t.IsClosedManifold()},
                                  {"topology", t.Describe()}}
                       .dump()
                << "\n";
      return 0;
    }
    throw InputError("unknown command " + command);
  } catch (const std::exception& e) {
    std::cerr << "surface_data: " << e.what() << "\n";
    return 2;
  }
}
