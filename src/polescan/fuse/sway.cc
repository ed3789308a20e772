#include "polescan/fuse/sway.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include "polescan/mesh/point_grid.h"
#include "polescan/util/error.h"

namespace polescan {

bool SlotAlignmentOptions::Check(std::string* why) const {
  if (rounds < 0 || iterations < 1 || !(max_distance_mm > 0) || !(max_normal_angle_deg > 0 && max_normal_angle_deg < 90) ||
      sample_stride < 1 || max_samples < 1000 || min_pairs < 6) {
    *why = "slot alignment: rounds >= 0, iterations >= 1, max_distance_mm > 0, normal angle in (0, 90), stride >= 1, "
           "min_pairs >= 6";
    return false;
  }
  return true;
}

namespace {

// The index of `points` nearest to q within `radius` among those `ok` accepts, -1 when none.
template <typename Accept>
int Nearest(const PointGrid& grid, const Eigen::Vector3f& q, const std::vector<Eigen::Vector3f>& points, double radius,
            Accept ok) {
  int best = -1;
  double best_d2 = radius * radius;
  grid.ForEachNear(q, radius, [&](int i) {
    const double d2 = (points[std::size_t(i)] - q).squaredNorm();
    // Ties go to the lower index: the same answer whatever the bucket order.
    if ((d2 < best_d2 || (d2 == best_d2 && best >= 0 && i < best)) && ok(i)) {
      best_d2 = d2;
      best = i;
    }
  });
  return best;
}

}  // namespace

SlotAlignment AlignTimeSlots(const std::vector<Eigen::Vector3f>& positions, const std::vector<Eigen::Vector3f>& normals,
                             const std::vector<int>& slot_of_point, int num_slots, const SlotAlignmentOptions& o) {
  std::string why;
  if (!o.Check(&why)) throw InputError(why);
  SlotAlignment out;
  out.corrected_from_measured.assign(std::size_t(num_slots), Rigid3d());
  out.overlap_rms_mm.assign(std::size_t(num_slots), 0.0);
  out.overlap_pairs.assign(std::size_t(num_slots), 0);
  std::vector<std::int64_t> count(std::size_t(num_slots), 0);
  for (int s : slot_of_point) ++count[std::size_t(s)];
  if (o.reference_slot >= 0 && o.reference_slot < num_slots && count[std::size_t(o.reference_slot)] > 0) {
    out.reference_slot = o.reference_slot;
  } else {
    for (int s = 0; s < num_slots; ++s) {
      if (count[std::size_t(s)] > count[std::size_t(out.reference_slot)]) out.reference_slot = s;
    }
  }
  const double cos_max = std::cos(o.max_normal_angle_deg * M_PI / 180);
  // One Gauss-Newton problem over every slot but the reference (6 unknowns
  // each), pairs re-found at every iteration: slots aligned one at a time
  // would each be pulled by the others' not yet corrected sway.
  std::vector<int> unknown(std::size_t(num_slots), -1);
  int m = 0;
  for (int s = 0; s < num_slots; ++s) {
    if (s != out.reference_slot && count[std::size_t(s)] > 0) unknown[std::size_t(s)] = m++;
  }
  if (m == 0) return out;
  std::vector<Eigen::Vector3f> current = positions, current_normals = normals;
  // One grid per slot over its measured points, built once: a query goes into
  // each slot's measured frame instead of the grids following the corrections.
  // Coarse cells (the first pairing distance) for the first iterations, fine
  // ones (a few points each) once the distance has shrunk.
  std::vector<std::vector<int>> points_of_slot(static_cast<std::size_t>(num_slots));
  for (std::size_t i = 0; i < positions.size(); ++i) points_of_slot[std::size_t(slot_of_point[i])].push_back(int(i));
  std::vector<PointGrid> coarse, fine;
  for (int s = 0; s < num_slots; ++s) {
    coarse.emplace_back(positions, points_of_slot[std::size_t(s)], o.max_distance_mm);
    fine.emplace_back(positions, points_of_slot[std::size_t(s)], 2.0);
  }
  double limit = o.max_distance_mm;  // shrinks to 3 x the RMS: pairs across an overlap's edge drop out
  const int total = o.rounds * o.iterations;
  for (int it = 0; it < total; ++it) {
    const std::vector<PointGrid>& grids = limit > 4.0 ? coarse : fine;
    std::vector<Rigid3d> measured_from_corrected;
    for (const Rigid3d& t : out.corrected_from_measured) measured_from_corrected.push_back(t.Inverse());
    Eigen::MatrixXd jtj = Eigen::MatrixXd::Zero(6 * m, 6 * m);
    Eigen::VectorXd jtr = Eigen::VectorXd::Zero(6 * m);
    std::vector<double> sum2(std::size_t(num_slots), 0);
    std::vector<int> pairs(std::size_t(num_slots), 0);
    int all_pairs = 0;
    double all_sum2 = 0;
    // Pairs in parallel (each sample's own slot), sums in order: the same at any thread count.
    const std::size_t stride = std::max(std::size_t(o.sample_stride),
                                        (current.size() + std::size_t(o.max_samples) - 1) / std::size_t(o.max_samples));
    const std::size_t samples = (current.size() + stride - 1) / stride;
    std::vector<int> mate(samples, -1);
#pragma omp parallel for schedule(static)
    for (std::size_t k = 0; k < samples; ++k) {
      const std::size_t i = k * stride;
      const int a = slot_of_point[i];
      const Eigen::Vector3f& pf = current[i];
      const Eigen::Vector3f& npf = current_normals[i];
      int q = -1;
      double q_d2 = limit * limit;
      for (int b = 0; b < num_slots; ++b) {
        if (b == a || count[std::size_t(b)] == 0) continue;
        const Rigid3d& back = measured_from_corrected[std::size_t(b)];
        const Eigen::Vector3f in_b = (back * pf.cast<double>()).cast<float>();
        const Eigen::Vector3f n_in_b = (back.rotation * npf.cast<double>()).cast<float>();
        const int j = Nearest(grids[std::size_t(b)], in_b, positions, limit, [&](int m2) {
          return normals[std::size_t(m2)].dot(n_in_b) >= cos_max;
        });
        if (j < 0) continue;
        const double d2 = (positions[std::size_t(j)] - in_b).squaredNorm();
        if (d2 < q_d2 || (d2 == q_d2 && j < q)) {
          q_d2 = d2;
          q = j;
        }
      }
      mate[k] = q;
    }
    for (std::size_t k = 0; k < samples; ++k) {
      const std::size_t i = k * stride;
      const int q = mate[k];
      if (q < 0) continue;
      const int a = slot_of_point[i];
      const Eigen::Vector3f& pf = current[i];
      const int b = slot_of_point[std::size_t(q)];
      const Eigen::Vector3d p = pf.cast<double>(), qq = current[std::size_t(q)].cast<double>();
      const Eigen::Vector3d n = current_normals[std::size_t(q)].cast<double>();
      const Eigen::Vector3d d = p - qq;
      const double r = n.dot(d);
      // r(a moved by (w_a, v_a), b moved by (w_b, v_b)), to first order.
      Eigen::Matrix<double, 6, 1> ja, jb;
      ja << p.cross(n), n;
      jb << -qq.cross(n) + n.cross(d), -n;
      const int ia = unknown[std::size_t(a)], ib = unknown[std::size_t(b)];
      if (ia >= 0) {
        jtj.block<6, 6>(6 * ia, 6 * ia) += ja * ja.transpose();
        jtr.segment<6>(6 * ia) += ja * r;
      }
      if (ib >= 0) {
        jtj.block<6, 6>(6 * ib, 6 * ib) += jb * jb.transpose();
        jtr.segment<6>(6 * ib) += jb * r;
      }
      if (ia >= 0 && ib >= 0) {
        jtj.block<6, 6>(6 * ia, 6 * ib) += ja * jb.transpose();
        jtj.block<6, 6>(6 * ib, 6 * ia) += jb * ja.transpose();
      }
      for (int s : {a, b}) {
        sum2[std::size_t(s)] += r * r;
        ++pairs[std::size_t(s)];
      }
      all_sum2 += r * r;
      ++all_pairs;
    }
    for (int s = 0; s < num_slots; ++s) {
      out.overlap_pairs[std::size_t(s)] = pairs[std::size_t(s)];
      out.overlap_rms_mm[std::size_t(s)] = pairs[std::size_t(s)] ? std::sqrt(sum2[std::size_t(s)] / pairs[std::size_t(s)]) : 0;
    }
    if (all_pairs < o.min_pairs) break;
    // A slot without enough pairs keeps its pose.
    for (int s = 0; s < num_slots; ++s) {
      const int k = unknown[std::size_t(s)];
      if (k >= 0 && pairs[std::size_t(s)] < o.min_pairs) {
        jtj.block(6 * k, 0, 6, 6 * m).setZero();
        jtj.block(0, 6 * k, 6 * m, 6).setZero();
        jtj.block<6, 6>(6 * k, 6 * k).setIdentity();
        jtr.segment<6>(6 * k).setZero();
      }
    }
    const Eigen::VectorXd step = -jtj.ldlt().solve(jtr);
    if (!step.allFinite()) break;
    double largest = 0;
    for (int s = 0; s < num_slots; ++s) {
      const int k = unknown[std::size_t(s)];
      if (k < 0) continue;
      const Eigen::Vector3d w = step.segment<3>(6 * k), v = step.segment<3>(6 * k + 3);
      const Eigen::Matrix3d dr =
          w.norm() > 0 ? Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix() : Eigen::Matrix3d::Identity();
      Rigid3d& t = out.corrected_from_measured[std::size_t(s)];
      t = Rigid3d(dr, v) * t;
      largest = std::max(largest, v.norm() + 1000 * w.norm());
    }
    for (std::size_t i = 0; i < positions.size(); ++i) {
      const Rigid3d& t = out.corrected_from_measured[std::size_t(slot_of_point[i])];
      current[i] = (t * positions[i].cast<double>()).cast<float>();
      current_normals[i] = (t.rotation * normals[i].cast<double>()).cast<float>();
    }
    limit = std::clamp(3 * std::sqrt(all_sum2 / all_pairs), 1.5, o.max_distance_mm);
    if (largest < 1e-3) break;  // under a micrometre at a metre
  }
  return out;
}

}  // namespace polescan
