#include "polescan/bundle/test_card.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace polescan {
namespace {

// Screen reflectance: a smooth, deterministic variation in [0.55, 1].
double Albedo(double x_mm, double y_mm) {
  return 0.775 + 0.225 * std::cos(x_mm / 97.0) * std::cos(y_mm / 131.0);
}

// What every pixel sees of the screen, computed once per rangefinder.
struct ScreenView {
  std::vector<double> albedo;            // per pixel
  std::vector<double> projector_u, projector_v;  // projector pixel lighting it (NaN: not lit)
};

ScreenView ViewScreen(const RangefinderCapture& rf, const TestCardOptions& options) {
  ScreenView view;
  const std::size_t n = std::size_t(rf.camera.width) * std::size_t(rf.camera.height);
  view.albedo.resize(n);
  view.projector_u.assign(n, std::nan(""));
  view.projector_v.assign(n, std::nan(""));
  const Rigid3d projector_from_camera = rf.camera_from_projector.Inverse();
  for (int v = 0; v < rf.camera.height; ++v) {
    for (int u = 0; u < rf.camera.width; ++u) {
      const std::size_t i = std::size_t(v) * rf.camera.width + u;
      const Eigen::Vector3d point = rf.camera.PixelToRay(Eigen::Vector2d(u, v)) * options.distance_mm;
      view.albedo[i] = Albedo(point.x(), point.y());
      const Eigen::Vector3d q = projector_from_camera * point;
      if (q.z() <= 0) continue;
      const Eigen::Vector2d pixel = rf.projector.lens.Project(q);
      if (!rf.projector.lens.Contains(pixel)) continue;
      view.projector_u[i] = pixel.x();
      view.projector_v[i] = pixel.y();
    }
  }
  return view;
}

// Relative light (0..1) a frame puts on the screen point lit by projector pixel (pu, pv).
double PatternLight(const RangefinderCapture& rf, const FrameSpec& spec, double pu, double pv) {
  if (spec.role == FrameRole::kWhite) return std::isnan(pu) ? 0.0 : 1.0;
  if (spec.role == FrameRole::kBlack || spec.role == FrameRole::kOther || std::isnan(pu)) return 0.0;
  const double coordinate = spec.axis == PatternAxis::kU ? pu : pv;
  if (spec.role == FrameRole::kPhaseShift) {
    return 0.5 + 0.5 * std::cos(2 * M_PI * coordinate / spec.period_px + spec.phase_rad);
  }
  const AxisCoding* coding = rf.sequence.Axis(spec.axis);
  // Stripe edges are in projector pixel-edge coordinates: pixel p spans [p - 0.5, p + 0.5).
  const double stripe_position = (coordinate + 0.5 - coding->offset_px) / coding->stripe_width_px;
  const long stripe = long(std::floor(stripe_position));
  if (stripe < 0 || stripe >= (1L << coding->code_bits)) return 0.0;
  const long code = spec.role == FrameRole::kGrayCode ? (stripe ^ (stripe >> 1)) : stripe;
  const bool on = ((code >> spec.bit) & 1) != 0;
  return (on != spec.inverse) ? 1.0 : 0.0;
}

double FullScale(const RangefinderCapture& rf) { return double((1u << rf.bit_depth) - 1); }

template <typename T>
Image<T> RenderFrame(const RangefinderCapture& rf, const ScreenView& view, int frame, const TestCardOptions& options) {
  const FrameSpec& spec = rf.sequence.frames.at(std::size_t(frame));
  const double full = FullScale(rf);
  Image<T> image(rf.camera.width, rf.camera.height, 1);
  for (std::size_t i = 0; i < image.data.size(); ++i) {
    const double light = PatternLight(rf, spec, view.projector_u[i], view.projector_v[i]);
    const double value = full * view.albedo[i] * (options.ambient + options.lit * light);
    image.data[i] = T(std::lround(std::clamp(value, 0.0, full)));
  }
  return image;
}

template <typename T>
Image<T> RenderTexture(const RangefinderCapture& rf, const ScreenView& view, const TestCardOptions& options) {
  const double full = FullScale(rf);
  const double tint[3] = {1.0, 0.82, 0.70};  // a warm, skin-like screen colour
  Image<T> image(rf.camera.width, rf.camera.height, rf.texture_channels);
  for (std::size_t i = 0; i < image.num_pixels(); ++i) {
    const double base = full * view.albedo[i] * (options.ambient + (std::isnan(view.projector_u[i]) ? 0.0 : options.lit));
    for (int c = 0; c < rf.texture_channels; ++c) {
      const double value = base * (rf.texture_channels == 3 ? tint[c] : 0.85);
      image.data[i * std::size_t(rf.texture_channels) + std::size_t(c)] = T(std::lround(std::clamp(value, 0.0, full)));
    }
  }
  return image;
}

}  // namespace

template <typename T>
Image<T> RenderTestCardFrame(const RangefinderCapture& rf, int frame, const TestCardOptions& options) {
  return RenderFrame<T>(rf, ViewScreen(rf, options), frame, options);
}

template <typename T>
Image<T> RenderTestCardTexture(const RangefinderCapture& rf, const TestCardOptions& options) {
  return RenderTexture<T>(rf, ViewScreen(rf, options), options);
}

template Image<std::uint8_t> RenderTestCardFrame<std::uint8_t>(const RangefinderCapture&, int, const TestCardOptions&);
template Image<std::uint16_t> RenderTestCardFrame<std::uint16_t>(const RangefinderCapture&, int, const TestCardOptions&);
template Image<std::uint8_t> RenderTestCardTexture<std::uint8_t>(const RangefinderCapture&, const TestCardOptions&);
template Image<std::uint16_t> RenderTestCardTexture<std::uint16_t>(const RangefinderCapture&, const TestCardOptions&);

void WriteTestCardBundle(const std::string& path, const CaptureMetadata& metadata,
                         const CaptureWriterOptions& writer_options, const TestCardOptions& options) {
  CaptureWriter writer(path, metadata, writer_options);
  for (int r = 0; r < int(metadata.rangefinders.size()); ++r) {
    const RangefinderCapture& rf = metadata.rangefinders[std::size_t(r)];
    const ScreenView view = ViewScreen(rf, options);
    const bool eight_bit = rf.pixel_type() == PixelType::kUint8;
    for (int f = 0; f < rf.num_frames(); ++f) {
      if (eight_bit) writer.WriteFrame(r, f, RenderFrame<std::uint8_t>(rf, view, f, options));
      else writer.WriteFrame(r, f, RenderFrame<std::uint16_t>(rf, view, f, options));
    }
    if (eight_bit) writer.WriteTexture(r, RenderTexture<std::uint8_t>(rf, view, options));
    else writer.WriteTexture(r, RenderTexture<std::uint16_t>(rf, view, options));
  }
  writer.Commit();
}

}  // namespace polescan
