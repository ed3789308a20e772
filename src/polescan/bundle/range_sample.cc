#include "polescan/bundle/range_sample.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "polescan/util/sha256.h"

namespace polescan {

void FillSampleRangeImage(RangeImage* image) {
  RangeImage& r = *image;
  const int w = r.width, h = r.height;
  const CameraModel& camera = r.camera;
  // A sphere on the optical axis at 1 m, filling about half of the smaller
  // half-extent of the view, so that the corners show background.
  const double distance_mm = 1000.0;
  const double radius_mm = 0.55 * distance_mm * std::min(0.5 * w / camera.fx, 0.5 * h / camera.fy);
  const Eigen::Vector3d centre(0, 0, distance_mm);
  const Rigid3d projector_from_camera = r.camera_from_projector.Inverse();
  const double highlight_px = std::max(1.0, 0.02 * w);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  // A band of columns across the right half of the sphere: foreign light.
  const double radius_px = radius_mm / distance_mm * camera.fx;
  const int band_first = int(std::floor(camera.cx + 0.3 * radius_px));
  const int band_last = band_first + int(0.1 * radius_px);

  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const std::size_t i = std::size_t(v) * std::size_t(w) + std::size_t(u);
      float* xyz = &r.xyz_mm[3 * i];
      xyz[0] = xyz[1] = xyz[2] = nan;
      for (std::vector<float>& plane : r.projector_px) plane[i] = nan;
      r.residual_px[i] = nan;

      const Eigen::Vector3d ray = camera.PixelToRay(Eigen::Vector2d(u, v));
      const double a = ray.squaredNorm(), b = -2.0 * ray.dot(centre), c = centre.squaredNorm() - radius_mm * radius_mm;
      const double discriminant = b * b - 4 * a * c;
      if (discriminant < 0) {
        // Background: nothing lit; every 7th pixel also has an unreliable bit.
        r.mask[i] = kRangeLowContrast | ((u + 3 * v) % 7 == 0 ? kRangeUnreliableBit : 0);
        r.estimate[i] = std::uint8_t(RangeEstimate::kNone);
        r.reason[i] = std::uint8_t(RangeReason::kLowContrast);
        r.contrast[i] = 0.01f + 0.01f * float((u + v) % 3) / 3.0f - ((u * v) % 5 == 0 ? 0.015f : 0.0f);
        continue;
      }
      const Eigen::Vector3d point = ((-b - std::sqrt(discriminant)) / (2 * a)) * ray;
      const Eigen::Vector3d normal = (point - centre) / radius_mm;
      const double cosine = std::max(0.0, -normal.dot(ray.normalized()));
      r.contrast[i] = float(0.15 + 0.6 * cosine);

      std::uint8_t reasons = 0;
      const Eigen::Vector3d in_projector = projector_from_camera * point;
      std::vector<float> coordinates;
      if (in_projector.z() <= 0) {
        reasons |= kRangeImpossibleCode;
      } else {
        const Eigen::Vector2d p = r.projector.lens.Project(in_projector);
        for (const PatternAxis axis : r.coded_axes) {
          const double coordinate = axis == PatternAxis::kU ? p.x() : p.y();
          const int size = axis == PatternAxis::kU ? r.projector.lens.width : r.projector.lens.height;
          if (coordinate < -0.5 || coordinate >= size - 0.5) reasons |= kRangeImpossibleCode;
          coordinates.push_back(float(coordinate));
        }
      }
      const double du = u - camera.cx, dv = v - camera.cy;
      if (du * du + dv * dv <= highlight_px * highlight_px) {
        reasons |= kRangeSaturated;
        r.contrast[i] = 0.97f;
      }
      if (u >= band_first && u <= band_last) {
        reasons |= kRangeInterfered | (v % 2 == 0 ? kRangeUnreliableBit : 0);
      }
      if ((7 * u + 13 * v) % 31 == 0) reasons |= kRangeUnreliableBit;
      if ((3 * u + 7 * v) % 41 == 0) reasons |= kRangeImpossibleCode;  // a code the sequence cannot produce
      if ((5 * u + 11 * v) % 37 == 0) {
        reasons |= kRangeInconsistent;
        r.residual_px[i] = 0.9f;  // the fit ran and was rejected
      }
      if (reasons) {
        r.mask[i] = reasons;
        r.estimate[i] = std::uint8_t(RangeEstimate::kNone);
        // One reason per pixel, in the decoder's precedence; the unreliable
        // ones alternate between too few edges and weak bits.
        RangeReason why = (u + v) % 2 == 0 ? RangeReason::kFewEdges : RangeReason::kWeakBits;
        if (reasons & kRangeInconsistent) why = RangeReason::kFitInconsistent;
        if (reasons & kRangeInterfered) why = RangeReason::kInterfered;
        if (reasons & kRangeImpossibleCode) why = RangeReason::kImpossibleCode;
        if (reasons & kRangeSaturated) why = RangeReason::kSaturated;
        r.reason[i] = std::uint8_t(why);
        continue;
      }
      r.mask[i] = kRangeValid;
      // Mostly the fine fit; every few pixels a fallback, and why.
      const int pick = (3 * u + 5 * v) % 23;
      RangeEstimate estimate = RangeEstimate::kFineFit;
      RangeReason why = RangeReason::kNone;
      if (pick == 1) estimate = RangeEstimate::kWideFit, why = RangeReason::kFewEdges;
      if (pick == 2) estimate = RangeEstimate::kNoiseFit, why = RangeReason::kFitInconsistent;
      if (pick == 3) estimate = RangeEstimate::kStripeCode, why = RangeReason::kFewEdges;
      if (pick == 4) estimate = RangeEstimate::kBlockCode, why = RangeReason::kFailedNeighbours;
      r.estimate[i] = std::uint8_t(estimate);
      r.reason[i] = std::uint8_t(why);
      xyz[0] = float(point.x());
      xyz[1] = float(point.y());
      xyz[2] = float(point.z());
      for (std::size_t axis = 0; axis < coordinates.size(); ++axis) r.projector_px[axis][i] = coordinates[axis];
      r.residual_px[i] = 0.03f + 0.02f * float((u + 2 * v) % 5) / 5.0f;
    }
  }
  // Texture: the contrast as grey (or slightly tinted RGB) at the capture's depth.
  const double full_scale = r.full_scale();
  for (std::size_t i = 0; i < r.num_pixels(); ++i) {
    for (int channel = 0; channel < r.texture_channels; ++channel) {
      const double value = std::clamp(double(r.contrast[i]), 0.0, 1.0) * (1.0 - 0.1 * channel);
      r.texture.data[i * std::size_t(r.texture_channels) + std::size_t(channel)] =
          std::uint16_t(std::lround(value * full_scale));
    }
  }
  r.UpdateCounts();
}

RangeBundle MakeSampleRangeBundle(const CaptureMetadata& capture) {
  Provenance provenance;
  provenance.tool = "polescan range sample";
  provenance.version = kRangeFormatVersion;
  provenance.git_revision = "sample";
  provenance.options = {{"scene", "sphere of the view's size at 1000 mm on an unlit background"}};
  RangeBundle bundle = MakeRangeBundleHeader(capture, "sample-capture.h5", Sha256Hex("sample capture"),
                                             "polescan range sample (format 1.1.0)", provenance);
  for (RangeImage& image : bundle.rangefinders) FillSampleRangeImage(&image);
  return bundle;
}

}  // namespace polescan
