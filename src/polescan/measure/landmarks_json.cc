#include "polescan/measure/landmarks_json.h"

namespace polescan {

nlohmann::json LandmarksToJson(const Landmarks& landmarks) {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [name, p] : landmarks) out[name] = {p.x(), p.y(), p.z()};
  return out;
}

Landmarks LandmarksFromJson(const JsonField& json) {
  Landmarks out;
  for (const std::string& name : json.Keys()) {
    const std::vector<double> p = json[name].Numbers(3);
    out[name] = Eigen::Vector3d(p[0], p[1], p[2]);
  }
  return out;
}

}  // namespace polescan
