#include "polescan/calib/rigid_fit.h"

#include <algorithm>
#include <cmath>

#include <Eigen/SVD>

#include "polescan/util/random.h"

namespace polescan {

namespace {

// Written out rather than Eigen::umeyama(src, dst, false), which solves the
// same problem with other rounding (its covariance divided by the count, the
// rotation built from the transposed decomposition): through it, 416 numbers
// of the demo's calibration file move in their last bits (by up to 2.5e-10), and
// archived calibrations must re-run to the same bytes. umeyama also does not
// report collinear points, which the caller needs refused.
bool FitSubset(const std::vector<Eigen::Vector3d>& p, const std::vector<Eigen::Vector3d>& q,
               const std::vector<std::size_t>& use, Rigid3d* out) {
  if (use.size() < 3) return false;
  Eigen::Vector3d cp = Eigen::Vector3d::Zero(), cq = Eigen::Vector3d::Zero();
  for (std::size_t i : use) {
    cp += p[i];
    cq += q[i];
  }
  cp /= double(use.size());
  cq /= double(use.size());
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  double spread = 0;
  for (std::size_t i : use) {
    h += (p[i] - cp) * (q[i] - cq).transpose();
    spread += (p[i] - cp).squaredNorm();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d s = svd.singularValues();
  // Collinear (or coincident) points leave the rotation about their line free.
  if (!(spread > 0) || !(s[1] > 1e-9 * s[0])) return false;
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  if ((svd.matrixV() * svd.matrixU().transpose()).determinant() < 0) d(2, 2) = -1;
  const Eigen::Matrix3d r = svd.matrixV() * d * svd.matrixU().transpose();
  *out = Rigid3d(r, cq - r * cp);
  return true;
}

std::vector<std::size_t> Within(const std::vector<Eigen::Vector3d>& p, const std::vector<Eigen::Vector3d>& q,
                                const Rigid3d& t, double limit) {
  std::vector<std::size_t> in;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if ((t * p[i] - q[i]).norm() <= limit) in.push_back(i);
  }
  return in;
}

double Rms(const std::vector<Eigen::Vector3d>& p, const std::vector<Eigen::Vector3d>& q, const Rigid3d& t,
           const std::vector<std::size_t>& use) {
  double sum = 0;
  for (std::size_t i : use) sum += (t * p[i] - q[i]).squaredNorm();
  return use.empty() ? 0 : std::sqrt(sum / double(use.size()));
}

}  // namespace

bool FitRigid(const std::vector<Eigen::Vector3d>& p, const std::vector<Eigen::Vector3d>& q, Rigid3d* q_from_p) {
  if (p.size() != q.size()) return false;
  std::vector<std::size_t> all(p.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  return FitSubset(p, q, all, q_from_p);
}

RobustFit RobustFitRigid(const std::vector<Eigen::Vector3d>& p, const std::vector<Eigen::Vector3d>& q,
                         const RobustFitOptions& o) {
  RobustFit out;
  const std::size_t n = std::min(p.size(), q.size());
  if (n < 3) return out;
  Random random(o.seed);
  std::vector<std::size_t> best;
  for (int it = 0; it < o.iterations; ++it) {
    std::vector<std::size_t> pick;
    while (pick.size() < 3) {
      const std::size_t k = std::size_t(random.Next() % n);
      if (std::find(pick.begin(), pick.end(), k) == pick.end()) pick.push_back(k);
    }
    Rigid3d t;
    if (!FitSubset(p, q, pick, &t)) continue;
    std::vector<std::size_t> in = Within(p, q, t, o.inlier_mm);
    if (in.size() > best.size()) best = std::move(in);
    if (best.size() == n) break;
  }
  if (best.size() < 3) return out;
  // Refit on the consensus, then re-select by the fit's own spread until stable.
  Rigid3d t;
  if (!FitSubset(p, q, best, &t)) return out;
  for (int round = 0; round < 5; ++round) {
    const double limit = std::max(o.min_inlier_mm, o.refine_sigmas * Rms(p, q, t, best));
    std::vector<std::size_t> in = Within(p, q, t, limit);
    if (in.size() < 3 || !FitSubset(p, q, in, &t)) return out;
    if (in == best) break;
    best = std::move(in);
  }
  out.ok = true;
  out.q_from_p = t;
  out.inlier.assign(n, false);
  for (std::size_t i : best) out.inlier[i] = true;
  out.inliers = int(best.size());
  out.rms_mm = Rms(p, q, t, best);
  return out;
}

}  // namespace polescan
