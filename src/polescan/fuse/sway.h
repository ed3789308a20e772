// Sway correction: a standing person moves between the time slots of a
// capture (the paper's 2 s), so the views of different slots see the body at
// slightly different poses and their overlaps do not meet. Each slot gets one
// rigid correction (the whole body moves as one in that time: an inverted
// pendulum about the ankles), found by point-to-plane ICP over the overlaps
// of every pair of slots at once (one Gauss-Newton problem, pairs found
// again at every iteration); the slot with the most points is the reference
// and stays put.
//
//   SlotAlignment a = AlignTimeSlots(positions, normals, slot_of_point, 4, {});
//   p_corrected = a.corrected_from_measured[slot] * p;
#pragma once

#include <vector>

#include <Eigen/Core>

#include "polescan/geometry/rigid3.h"

namespace polescan {

struct SlotAlignmentOptions {
  int rounds = 2;                 // rounds x iterations Gauss-Newton steps at most
  int iterations = 6;
  double max_distance_mm = 10;    // a pair farther apart is not an overlap
  double max_normal_angle_deg = 30;
  int sample_stride = 6;          // every 6th point pairs up ...
  int max_samples = 200000;       // ... or fewer, for large clouds
  int min_pairs = 200;            // fewer: the slot has no usable overlap and keeps its pose
  int reference_slot = -1;        // the slot the others align to; -1, or a slot without points: the one of most points
  bool Check(std::string* why) const;
};

struct SlotAlignment {
  int reference_slot = 0;
  std::vector<Rigid3d> corrected_from_measured;  // per slot
  std::vector<double> overlap_rms_mm;            // per slot after alignment (0 for the reference and lone slots)
  std::vector<int> overlap_pairs;                // per slot, in the last iteration
};

SlotAlignment AlignTimeSlots(const std::vector<Eigen::Vector3f>& positions, const std::vector<Eigen::Vector3f>& normals,
                             const std::vector<int>& slot_of_point, int num_slots, const SlotAlignmentOptions& options);

}  // namespace polescan
