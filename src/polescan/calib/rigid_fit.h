// The Euclidean transform that best maps one point set onto another in the
// least-squares sense: the paper's equation 1, min over R, t of
// sum |R p_i + t - q_i|^2, solved in closed form (Arun, Huang and Blostein
// 1987; Umeyama 1991): the SVD of the centred cross-covariance, with the
// reflection case turned into the nearest rotation.
//
// RobustFitRigid first finds the largest consistent subset (RANSAC over
// triples, deterministic), so a misidentified point cannot pull the fit.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "polescan/geometry/rigid3.h"

namespace polescan {

// q ~ T * p; needs at least 3 points not on one line (false otherwise).
bool FitRigid(const std::vector<Eigen::Vector3d>& p, const std::vector<Eigen::Vector3d>& q, Rigid3d* q_from_p);

struct RobustFitOptions {
  double inlier_mm = 3.0;       // RANSAC: a point within this of its mate after the transform is an inlier
  double refine_sigmas = 4.0;   // after the fit, inliers are those within max(min_inlier_mm, this x RMS)
  double min_inlier_mm = 1.0;
  int iterations = 300;
  std::uint64_t seed = 1;
};

struct RobustFit {
  bool ok = false;
  Rigid3d q_from_p;
  std::vector<bool> inlier;  // per point
  int inliers = 0;
  double rms_mm = 0;         // over the inliers
};

RobustFit RobustFitRigid(const std::vector<Eigen::Vector3d>& p, const std::vector<Eigen::Vector3d>& q,
                         const RobustFitOptions& options = {});

}  // namespace polescan
