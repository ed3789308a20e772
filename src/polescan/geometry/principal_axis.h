// The mean of a set of points and the direction in which they spread most
// (the eigenvector of their scatter matrix with the largest eigenvalue):
//
//   const PrincipalAxis<3> axis = FindPrincipalAxis(points);   // 3D or 2D points
//   axis.mean, axis.direction (unit; its sign is the eigen solver's)
#pragma once

#include <vector>

#include <Eigen/Dense>

namespace polescan {

template <int N>
struct PrincipalAxis {
  Eigen::Matrix<double, N, 1> mean = Eigen::Matrix<double, N, 1>::Zero();
  Eigen::Matrix<double, N, 1> direction = Eigen::Matrix<double, N, 1>::UnitX();
};

// Points must not be empty.
template <int N>
PrincipalAxis<N> FindPrincipalAxis(const std::vector<Eigen::Matrix<double, N, 1>>& points) {
  PrincipalAxis<N> axis;
  for (const auto& p : points) axis.mean += p;
  axis.mean /= double(points.size());
  Eigen::Matrix<double, N, N> scatter = Eigen::Matrix<double, N, N>::Zero();
  for (const auto& p : points) scatter += (p - axis.mean) * (p - axis.mean).transpose();
  axis.direction = Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>>(scatter).eigenvectors().col(N - 1);
  return axis;
}

}  // namespace polescan
