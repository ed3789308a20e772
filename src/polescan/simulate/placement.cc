#include "polescan/simulate/placement.h"

#include "polescan/util/error.h"

namespace polescan {
namespace {

bool AxisVector(const std::string& text, Eigen::Vector3d* axis) {
  if (text.size() != 2 || (text[0] != '+' && text[0] != '-')) return false;
  const double sign = text[0] == '+' ? 1.0 : -1.0;
  switch (text[1]) {
    case 'x': *axis = sign * Eigen::Vector3d::UnitX(); return true;
    case 'y': *axis = sign * Eigen::Vector3d::UnitY(); return true;
    case 'z': *axis = sign * Eigen::Vector3d::UnitZ(); return true;
    default: return false;
  }
}

bool UnitScale(const std::string& units, double* scale) {
  if (units == "mm") *scale = 1;
  else if (units == "cm") *scale = 10;
  else if (units == "dm") *scale = 100;
  else if (units == "m") *scale = 1000;
  else return false;
  return true;
}

}  // namespace

bool MeshPlacementOptions::Check(std::string* why) const {
  double scale;
  Eigen::Vector3d u, f;
  if (!UnitScale(units, &scale)) {
    if (why) *why = "--mesh-units: unknown unit \"" + units + "\" (mm, cm, dm or m)";
    return false;
  }
  if (!AxisVector(up, &u)) {
    if (why) *why = "--mesh-up: \"" + up + "\" is not one of +x -x +y -y +z -z";
    return false;
  }
  if (!AxisVector(front, &f)) {
    if (why) *why = "--mesh-front: \"" + front + "\" is not one of +x -x +y -y +z -z";
    return false;
  }
  if (std::abs(u.dot(f)) > 0.5) {
    if (why) *why = "--mesh-up and --mesh-front must be different axes";
    return false;
  }
  return true;
}

TriangleMesh PlaceStanding(TriangleMesh mesh, const MeshPlacementOptions& options) {
  std::string why;
  if (!options.Check(&why)) throw InputError(why);
  double scale = 1;
  UnitScale(options.units, &scale);
  Eigen::Vector3d up, front;
  AxisVector(options.up, &up);
  AxisVector(options.front, &front);
  // Rows of the rotation are the file's axes that become world X, Y, Z.
  Eigen::Matrix3d world_from_file;
  world_from_file.row(0) = front.transpose();
  world_from_file.row(2) = up.transpose();
  world_from_file.row(1) = up.cross(front).transpose();
  mesh.Scale(scale);
  mesh.Transform(Rigid3d(world_from_file, Eigen::Vector3d::Zero()));
  const Eigen::Vector3d lo = mesh.Min(), hi = mesh.Max();
  mesh.Transform(Rigid3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.5 * (lo.x() + hi.x()), -0.5 * (lo.y() + hi.y()), -lo.z())));
  return mesh;
}

}  // namespace polescan
