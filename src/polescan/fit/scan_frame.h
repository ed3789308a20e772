// Where a standing person is in a scan, found on the cloud itself: the
// floor (z = 0 of the calibrated world), stature, facing direction, the
// trunk's centre; and the checks that the cloud is one standing person at
// all (not empty, feet on the floor, two legs, one trunk).
//
//   const ScanFrame frame = FindScanFrame(cloud, "S1/cloud.ply");
//   frame.forward   // unit, horizontal: the way the subject faces
#pragma once

#include <string>

#include <Eigen/Core>

#include "polescan/mesh/point_cloud.h"

namespace polescan {

struct ScanFrame {
  double stature_mm = 0;                             // highest point above the floor (z = 0)
  Eigen::Vector3d forward = Eigen::Vector3d::UnitX();  // horizontal unit vector the subject faces
  Eigen::Vector3d left = Eigen::Vector3d::UnitY();     // horizontal, the subject's left (up x forward... = Z x forward)
  Eigen::Vector3d trunk_centre = Eigen::Vector3d::Zero();  // on the floor, below the middle of the trunk
  int legs = 0;                                      // separate columns at 30 % of the stature
};

// InputError naming `what` and the problem: "no points"; "the lowest points
// lie 480 mm above the floor: the scan misses the feet"; "1 column at 30 % of
// its height where a standing person has 2 legs (not a person?)"; "4 columns
// ... (more than one person?)"; a stature outside 900-2300 mm.
ScanFrame FindScanFrame(const PointCloud& cloud, const std::string& what);

}  // namespace polescan
