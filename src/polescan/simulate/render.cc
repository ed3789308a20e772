#include "polescan/simulate/render.h"

#include <algorithm>
#include <cstdlib>
#include <array>
#include <cmath>
#include <map>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "polescan/util/error.h"
#include "polescan/util/random.h"

namespace polescan {

bool SensorOptions::Check(std::string* why) const {
  if (!(full_well_e > 0 && read_noise_e >= 0 && black_level_fraction >= 0 && black_level_fraction < 0.5)) {
    if (why) *why = "sensor: full_well_e > 0, read_noise_e >= 0, black_level_fraction in [0, 0.5)";
    return false;
  }
  return true;
}

bool LightOptions::Check(std::string* why) const {
  if (!(pattern_white_level > 0 && ambient_level >= 0 && texture_level > 0)) {
    if (why) *why = "light: levels must be positive (ambient may be 0)";
    return false;
  }
  return true;
}

bool BlurOptions::Check(std::string* why) const {
  if (!(projector_blur_px >= 0 && slit_blur_px >= 0 && camera_psf_px >= 0 && aperture_mm >= 0 && subsurface_mm >= 0 &&
        subsurface_fraction >= 0 && subsurface_fraction <= 1)) {
    if (why) *why = "blur: sigmas and aperture must be >= 0, subsurface_fraction in [0, 1]";
    return false;
  }
  if (!(glare_fraction >= 0 && glare_fraction < 1 && glare_sigma_fraction > 0 && glare_sigma_fraction <= 1)) {
    if (why) *why = "blur: glare_fraction must be in [0, 1) and glare_sigma_fraction in (0, 1]";
    return false;
  }
  return true;
}

bool RenderOptions::Check(std::string* why) const { return sensor.Check(why) && light.Check(why) && blur.Check(why); }

namespace {

// Standard normal CDF from a table (1/256 steps on [-8, 8], linear
// interpolation, error < 1e-6): the inner loop evaluates it tens of millions of times.
class NormalCdfTable {
 public:
  NormalCdfTable() {
    for (int i = 0; i < kSize; ++i) {
      const double x = kMin + double(i) / kPerUnit;
      values_[std::size_t(i)] = 0.5 * std::erfc(-x / std::sqrt(2.0));
    }
  }
  double operator()(double x) const {
    if (x <= kMin) return 0.0;
    if (x >= -kMin) return 1.0;
    const double position = (x - kMin) * kPerUnit;
    const int i = int(position);
    const double t = position - i;
    return values_[std::size_t(i)] + t * (values_[std::size_t(i) + 1] - values_[std::size_t(i)]);
  }

 private:
  static constexpr double kMin = -8.0;
  static constexpr int kPerUnit = 256;
  static constexpr int kSize = 16 * kPerUnit + 2;
  std::array<double, kSize> values_;
};

const NormalCdfTable& Phi() {
  static const NormalCdfTable table;
  return table;
}

int CodeBit(FrameRole role, long stripe, int bit) {
  const long code = role == FrameRole::kGrayCode ? (stripe ^ (stripe >> 1)) : stripe;
  return int((code >> bit) & 1);
}

}  // namespace

double BlurredPattern(const FrameSpec& frame, const PatternSequence& sequence, const ProjectorModel& projector,
                      double coordinate, double sigma) {
  switch (frame.role) {
    case FrameRole::kWhite: return 1.0;
    case FrameRole::kBlack: case FrameRole::kOther: return 0.0;
    case FrameRole::kPhaseShift: {
      const double attenuation = std::exp(-2 * M_PI * M_PI * sigma * sigma / (frame.period_px * frame.period_px));
      return 0.5 + 0.5 * attenuation * std::cos(2 * M_PI * coordinate / frame.period_px + frame.phase_rad);
    }
    case FrameRole::kGrayCode: case FrameRole::kBinaryCode: break;
  }
  const AxisCoding* coding = sequence.Axis(frame.axis);
  if (!coding) return 0.0;
  const double size = frame.axis == PatternAxis::kU ? projector.lens.width : projector.lens.height;
  const double w = coding->stripe_width_px, offset = coding->offset_px;
  // In stripe units: stripe s covers [s, s + 1).
  const double x = (coordinate + 0.5 - offset) / w;
  const double sx = std::max(sigma / w, 1e-6);
  const double lo = std::max(0.0, -offset / w);                            // start of code and field
  const double hi = std::min(double(1L << coding->code_bits), (size - offset) / w);  // end of code or field
  const double x0 = x - 6 * sx, x1 = x + 6 * sx;
  if (x1 <= lo || x0 >= hi) return 0.0;
  const int invert = frame.inverse ? 1 : 0;
  auto hard = [&](double y) -> int {
    if (y < lo || y >= hi) return 0;
    return CodeBit(frame.role, long(std::floor(y)), frame.bit) ^ invert;
  };
  double value = hard(x0);
  const NormalCdfTable& phi = Phi();
  if (x0 < lo && lo <= x1) value += hard(lo) * phi((x - lo) / sx);
  if (x0 < hi && hi <= x1) value -= hard(std::nextafter(hi, lo)) * phi((x - hi) / sx);
  // The bit changes only at multiples of 2^bit (Gray code: odd multiples).
  const long step = 1L << frame.bit;
  const long first = long(std::floor(std::max(x0, lo) / double(step))) + 1;
  const long last = long(std::floor(std::min(x1, hi) / double(step)));
  for (long m = first; m <= last; ++m) {
    const long b = m * step;
    if (double(b) <= lo || double(b) >= hi) continue;
    const int jump = (CodeBit(frame.role, b, frame.bit) ^ invert) - (CodeBit(frame.role, b - 1, frame.bit) ^ invert);
    if (jump != 0) value += jump * phi((x - double(b)) / sx);
  }
  return std::clamp(value, 0.0, 1.0);
}

namespace {

constexpr int kMaxLights = 16;

// How one light reaches one surface point.
struct LitBy {
  int light = -1;
  double irradiance = 0;       // cos(incidence) * (reference distance / distance)^2
  double coordinate[2] = {0, 0};  // projector pixel (u, v)
  double sigma[2] = {0, 0};       // blur along u and v, projector pixels
  double subsurface[2] = {0, 0};  // subsurface spread along u and v, projector pixels
};

struct PixelShading {
  bool hit = false;
  bool skin = false;
  double pattern_reflectance = 0;  // for the projectors' light
  double ambient_reflectance = 0;  // for white room light
  Eigen::Vector3d rgb = Eigen::Vector3d::Zero();
  double vignetting = 1;
  int num_lit = 0;
  LitBy lit[kMaxLights];
  // Truth.
  float depth = std::numeric_limits<float>::quiet_NaN();
  float own_u = std::numeric_limits<float>::quiet_NaN(), own_v = std::numeric_limits<float>::quiet_NaN();
  std::uint8_t flags = 0;
};

struct Context {
  const RayScene* scene;
  const Subject* subject;
  const CameraSetup* camera;
  const std::vector<LightSource>* lights;
  const RenderOptions* options;
  const std::vector<Eigen::Vector3d>* rays;  // camera frame, (x, y, 1) per pixel
  std::vector<Rigid3d> projector_from_world;
};

Eigen::Vector3d TangentIntersection(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                    const Eigen::Vector3d& point, const Eigen::Vector3d& normal) {
  const double denominator = direction.dot(normal);
  if (std::abs(denominator) < 1e-9 * direction.norm()) return point + direction.normalized() * 50.0;
  Eigen::Vector3d hit = origin + direction * ((point - origin).dot(normal) / denominator);
  const Eigen::Vector3d offset = hit - point;
  if (offset.norm() > 50.0) hit = point + offset.normalized() * 50.0;  // grazing: cap the footprint
  return hit;
}

// The transforms of one subject pose (a geometry epoch), shared by all its pixels.
struct EpochFrames {
  Rigid3d subject_from_camera;
  Rigid3d camera_from_subject;
  std::vector<Rigid3d> projector_from_subject;  // per light
  std::vector<Eigen::Vector3d> light_centre;    // per light, subject frame
};

EpochFrames MakeEpochFrames(const Context& c, const Rigid3d& subject_from_world) {
  EpochFrames e;
  e.subject_from_camera = subject_from_world * c.camera->world_from_camera;
  e.camera_from_subject = e.subject_from_camera.Inverse();
  const Rigid3d world_from_subject = subject_from_world.Inverse();
  for (const Rigid3d& projector_from_world : c.projector_from_world) {
    e.projector_from_subject.push_back(projector_from_world * world_from_subject);
    e.light_centre.push_back(e.projector_from_subject.back().Inverse().translation);
  }
  return e;
}

PixelShading Shade(const Context& c, int u, int v, const EpochFrames& frames) {
  PixelShading s;
  const CameraSetup& camera = *c.camera;
  const RangefinderCapture& rf = *camera.capture;
  const int width = rf.camera.width, height = rf.camera.height;
  const Eigen::Vector3d& ray_in_camera = (*c.rays)[std::size_t(v) * width + u];
  s.vignetting = c.options->light.vignetting ? 1.0 / std::pow(ray_in_camera.squaredNorm(), 2) : 1.0;
  const Rigid3d& subject_from_camera = frames.subject_from_camera;
  const Eigen::Vector3d origin = subject_from_camera.translation;
  const Eigen::Vector3d direction = subject_from_camera.rotation * ray_in_camera;
  const RayHit hit = c.scene->Intersect(origin, direction);
  if (!hit.hit || hit.normal.dot(direction) >= 0) return s;  // missed, or seen from inside
  s.hit = true;
  s.flags |= kTruthHit;
  const Eigen::Vector3d& p = hit.point;
  const Eigen::Vector3d& n = hit.normal;
  const Eigen::Vector3d p_in_camera = frames.camera_from_subject * p;
  s.depth = float(p_in_camera.z());

  // The pixel's footprint on the tangent plane, from the neighbouring pixels' rays.
  const int un = u + 1 < width ? u + 1 : u - 1, vn = v + 1 < height ? v + 1 : v - 1;
  const Eigen::Vector3d ray_u = subject_from_camera.rotation * (*c.rays)[std::size_t(v) * width + un];
  const Eigen::Vector3d ray_v = subject_from_camera.rotation * (*c.rays)[std::size_t(vn) * width + u];
  Footprint footprint;
  footprint.du = TangentIntersection(origin, ray_u, p, n) - p;
  footprint.dv = TangentIntersection(origin, ray_v, p, n) - p;

  const SurfaceReflectance reflectance = c.subject->Reflectance(p, hit.face, footprint);
  s.skin = reflectance.skin;
  s.rgb = reflectance.rgb;
  s.ambient_reflectance = 0.299 * reflectance.rgb.x() + 0.587 * reflectance.rgb.y() + 0.114 * reflectance.rgb.z();
  if (s.skin) s.flags |= kTruthSkin;
  if (reflectance.calibration_target) s.flags |= kTruthTarget;

  const BlurOptions& blur = c.options->blur;
  const double focus = camera.focus_distance_mm;
  const double defocus_px = 0.25 * rf.camera.fx * blur.aperture_mm * std::abs(1.0 / focus - 1.0 / std::max(1.0, double(s.depth)));
  const double camera_sigma2 = blur.camera_psf_px * blur.camera_psf_px + defocus_px * defocus_px + 1.0 / 12.0;
  const Eigen::Vector3d t1 = n.cross(std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY()).normalized();
  const Eigen::Vector3d t2 = n.cross(t1);

  for (int l = 0; l < int(c.lights->size()); ++l) {
    const LightSource& light = (*c.lights)[std::size_t(l)];
    const bool own = l == camera.own_light;
    const Rigid3d& projector_from_subject = frames.projector_from_subject[std::size_t(l)];
    const Eigen::Vector3d q = projector_from_subject * p;
    if (q.z() <= 0) continue;
    const Eigen::Vector2d pixel = light.model.lens.Project(q);
    if (!light.model.lens.Contains(pixel)) continue;
    // From here the point is inside this projector's field.
    const Eigen::Vector3d to_light = frames.light_centre[std::size_t(l)] - p;
    const double distance = to_light.norm();
    const double cos_incidence = n.dot(to_light) / distance;
    const bool lit = cos_incidence > 0 && !c.scene->Occluded(p + 0.05 * n, to_light, 1e-4, 1.0 - 1e-4);
    if (!lit) {
      if (own) s.flags |= kTruthShadowed;
      continue;
    }
    if (own) {
      s.flags |= kTruthLit;
      s.own_u = float(pixel.x());
      s.own_v = float(pixel.y());
    } else {
      s.flags |= kTruthInterfered;
    }
    if (s.num_lit == kMaxLights) continue;
    LitBy& by = s.lit[s.num_lit++];
    by.light = l;
    const double ratio = light.reference_distance_mm / distance;
    by.irradiance = cos_incidence * ratio * ratio;
    by.coordinate[0] = pixel.x();
    by.coordinate[1] = pixel.y();
    const Eigen::Vector2d du = light.model.lens.Project(projector_from_subject * (p + footprint.du)) - pixel;
    const Eigen::Vector2d dv = light.model.lens.Project(projector_from_subject * (p + footprint.dv)) - pixel;
    const Eigen::Vector2d g1 = light.model.lens.Project(projector_from_subject * (p + t1)) - pixel;  // per mm
    const Eigen::Vector2d g2 = light.model.lens.Project(projector_from_subject * (p + t2)) - pixel;
    for (int axis = 0; axis < 2; ++axis) {
      const double jacobian2 = du[axis] * du[axis] + dv[axis] * dv[axis];
      const double source_blur =
          light.model.kind == ProjectorKind::kLaserSlitScanner ? blur.slit_blur_px : blur.projector_blur_px;
      by.sigma[axis] = std::sqrt(source_blur * source_blur + camera_sigma2 * jacobian2);
      by.subsurface[axis] = s.skin ? blur.subsurface_mm * std::sqrt(g1[axis] * g1[axis] + g2[axis] * g2[axis]) : 0.0;
    }
    if (light.model.kind == ProjectorKind::kLaserSlitScanner) {
      s.pattern_reflectance = reflectance.laser;
    } else {
      s.pattern_reflectance = s.ambient_reflectance;
    }
  }
  if (s.pattern_reflectance == 0) s.pattern_reflectance = reflectance.laser;
  return s;
}

// Light (0..1 of the pattern's full brightness) a light's frame puts on a point.
double PatternValue(const Context& c, const LitBy& by, int frame, bool skin) {
  const LightSource& light = (*c.lights)[std::size_t(by.light)];
  if (frame >= light.sequence->num_frames()) return 0.0;
  const FrameSpec& spec = light.sequence->frames[std::size_t(frame)];
  if (spec.role == FrameRole::kWhite) return 1.0;
  if (spec.role == FrameRole::kBlack || spec.role == FrameRole::kOther) return 0.0;
  const int axis = spec.axis == PatternAxis::kU ? 0 : 1;
  const double direct = BlurredPattern(spec, *light.sequence, light.model, by.coordinate[axis], by.sigma[axis]);
  if (!skin || c.options->blur.subsurface_fraction <= 0 || by.subsurface[axis] <= 0) return direct;
  const double spread = std::hypot(by.sigma[axis], by.subsurface[axis]);
  const double scattered = BlurredPattern(spec, *light.sequence, light.model, by.coordinate[axis], spread);
  const double g = c.options->blur.subsurface_fraction;
  return (1 - g) * direct + g * scattered;
}

// The veiling glare (BlurOptions::glare_fraction): image <- (1 - f) image +
// f (Gaussian of sigma_px * image), the Gaussian as three box filters along
// rows and then columns (light beyond the image is lost, none comes in).
// Sums in a fixed order: the same values on any machine.
void ApplyGlare(std::vector<double>* image, int width, int height, double fraction, double sigma_px) {
  if (fraction <= 0) return;
  // Three boxes of width 2 r + 1 have a variance of 3 ((2 r + 1)^2 - 1) / 12.
  const int r = std::max(1, int(std::lround((std::sqrt(4.0 * sigma_px * sigma_px + 1.0) - 1.0) / 2.0)));
  std::vector<double> wide(*image), line, sums;
  auto box = [&](double* data, int count, std::ptrdiff_t stride) {
    line.resize(std::size_t(count));
    sums.resize(std::size_t(count) + 1);
    for (int pass = 0; pass < 3; ++pass) {
      sums[0] = 0;
      for (int k = 0; k < count; ++k) sums[std::size_t(k) + 1] = sums[std::size_t(k)] + data[std::ptrdiff_t(k) * stride];
      for (int k = 0; k < count; ++k) {
        const int lo = std::max(0, k - r), hi = std::min(count, k + r + 1);
        line[std::size_t(k)] = (sums[std::size_t(hi)] - sums[std::size_t(lo)]) / double(2 * r + 1);
      }
      for (int k = 0; k < count; ++k) data[std::ptrdiff_t(k) * stride] = line[std::size_t(k)];
    }
  };
  for (int v = 0; v < height; ++v) box(wide.data() + std::size_t(v) * std::size_t(width), width, 1);
  for (int u = 0; u < width; ++u) box(wide.data() + u, height, std::ptrdiff_t(width));
  for (std::size_t i = 0; i < image->size(); ++i) (*image)[i] = (1 - fraction) * (*image)[i] + fraction * wide[i];
}

// Electrons -> digital number with shot and read noise.
std::uint16_t Digitise(double electrons, const SensorOptions& sensor, bool noise, double gain, double black,
                       double full_scale, Random& random) {
  double e = std::max(0.0, electrons);
  if (noise && sensor.shot_noise) e = e < 30 ? double(random.Poisson(e)) : e + std::sqrt(e) * random.Normal();
  if (noise && sensor.read_noise) e += sensor.read_noise_e * random.Normal();
  const double dn = std::round(e / gain + black);
  return std::uint16_t(std::clamp(dn, 0.0, full_scale));
}

}  // namespace

RenderedView RenderCamera(const RayScene& scene, const Subject& subject, const CameraSetup& camera,
                          const std::vector<LightSource>& lights, const std::vector<Rigid3d>& subject_from_world,
                          const Rigid3d& texture_subject_from_world, const RenderOptions& options, std::uint64_t seed) {
  std::string why;
  if (!options.Check(&why)) throw InputError("render options: " + why);
  const RangefinderCapture& rf = *camera.capture;
  const int width = rf.camera.width, height = rf.camera.height, num_frames = rf.num_frames();
  if (int(subject_from_world.size()) != num_frames) throw InternalError("RenderCamera: one subject pose per frame");
  if (lights.size() > std::size_t(kMaxLights)) throw InputError("more than 16 projectors in one time slot");

  std::vector<Eigen::Vector3d> rays(std::size_t(width) * std::size_t(height));
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) rays[std::size_t(v) * width + u] = rf.camera.PixelToRay(Eigen::Vector2d(u, v));
  }
  Context context{&scene, &subject, &camera, &lights, &options, &rays, {}};
  for (const LightSource& light : lights) context.projector_from_world.push_back(light.world_from_projector.Inverse());

  // Geometry epochs: distinct subject poses among the frames, plus the texture's.
  std::vector<Rigid3d> epochs;
  auto epoch_of = [&epochs](const Rigid3d& pose) {
    for (std::size_t e = 0; e < epochs.size(); ++e) {
      if (epochs[e].ToMatrix() == pose.ToMatrix()) return int(e);
    }
    epochs.push_back(pose);
    return int(epochs.size()) - 1;
  };
  std::vector<int> frame_epoch;
  for (const Rigid3d& pose : subject_from_world) frame_epoch.push_back(epoch_of(pose));
  const int texture_epoch = epoch_of(texture_subject_from_world);
  std::vector<EpochFrames> epoch_frames;
  for (const Rigid3d& pose : epochs) epoch_frames.push_back(MakeEpochFrames(context, pose));

  RenderedView view;
  view.frames.assign(std::size_t(num_frames), ImageU16(width, height, 1));
  view.texture = ImageU16(width, height, rf.texture_channels);
  RangefinderTruth& truth = view.truth;
  truth.id = rf.id;
  truth.width = width;
  truth.height = height;
  truth.world_from_camera = camera.world_from_camera;
  truth.camera_from_projector = camera.camera_from_projector;
  const std::size_t n = std::size_t(width) * std::size_t(height);
  truth.depth_mm.assign(n, std::numeric_limits<float>::quiet_NaN());
  truth.projector_u.assign(n, std::numeric_limits<float>::quiet_NaN());
  truth.projector_v.assign(n, std::numeric_limits<float>::quiet_NaN());
  truth.flags.assign(n, 0);

  const double full_scale = double((1u << rf.bit_depth) - 1);
  const SensorOptions& sensor = options.sensor;
  const double gain = sensor.full_well_e / full_scale;  // electrons per DN
  const double black = sensor.black_level_fraction * full_scale;
  const LightOptions& light_options = options.light;

  // The expected electrons of every frame and texture channel first (the
  // glare needs whole images), then the sensor's noise and quantisation.
  const int channels = rf.texture_channels;
  std::vector<std::vector<double>> frame_electrons(std::size_t(num_frames), std::vector<double>(n, 0.0));
  std::vector<std::vector<double>> texture_electrons(std::size_t(channels), std::vector<double>(n, 0.0));
  tbb::parallel_for(tbb::blocked_range<int>(0, height, 2), [&](const tbb::blocked_range<int>& rows) {
    std::vector<PixelShading> shading(static_cast<std::size_t>(width));
    for (int v = rows.begin(); v != rows.end(); ++v) {
      const std::size_t row0 = std::size_t(v) * std::size_t(width);
      for (int e = 0; e < int(epochs.size()); ++e) {
        const EpochFrames& frames = epoch_frames[std::size_t(e)];
        for (int u = 0; u < width; ++u) shading[std::size_t(u)] = Shade(context, u, v, frames);
        for (int f = 0; f < num_frames; ++f) {
          if (frame_epoch[std::size_t(f)] != e) continue;
          const double exposure = rf.exposure_s[std::size_t(f)] / camera.reference_exposure_s;
          double* row = frame_electrons[std::size_t(f)].data() + row0;
          for (int u = 0; u < width; ++u) {
            const PixelShading& s = shading[std::size_t(u)];
            double signal = 0;
            if (s.hit) {
              signal = light_options.ambient_level * s.ambient_reflectance;
              for (int k = 0; k < s.num_lit; ++k) {
                signal += light_options.pattern_white_level * s.pattern_reflectance * s.lit[k].irradiance *
                          PatternValue(context, s.lit[k], f, s.skin);
              }
            }
            row[u] = sensor.full_well_e * s.vignetting * exposure * signal;
          }
        }
        if (e != texture_epoch) continue;
        for (int u = 0; u < width; ++u) {
          const PixelShading& s = shading[std::size_t(u)];
          for (int ch = 0; ch < channels; ++ch) {
            const double reflectance = !s.hit ? 0.0 : channels == 3 ? s.rgb[ch] : s.ambient_reflectance;
            texture_electrons[std::size_t(ch)][row0 + std::size_t(u)] =
                sensor.full_well_e * s.vignetting * light_options.texture_level * reflectance;
          }
          const std::size_t i = row0 + std::size_t(u);
          truth.depth_mm[i] = s.depth;
          truth.projector_u[i] = s.own_u;
          truth.projector_v[i] = s.own_v;
          truth.flags[i] = s.flags;
        }
      }
    }
  });
  const BlurOptions& blur = options.blur;
  tbb::parallel_for(0, num_frames + channels, [&](int k) {
    std::vector<double>& image = k < num_frames ? frame_electrons[std::size_t(k)] : texture_electrons[std::size_t(k - num_frames)];
    ApplyGlare(&image, width, height, blur.glare_fraction, blur.glare_sigma_fraction * double(width));
  });
  tbb::parallel_for(tbb::blocked_range<int>(0, height, 2), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v != rows.end(); ++v) {
      // One stream per row, drawn in the order the frames' epochs come and
      // then the texture: the same numbers whatever thread renders it.
      Random random(SeedFrom("render/" + rf.id, seed * 1000003ULL + std::uint64_t(v)));
      const std::size_t row0 = std::size_t(v) * std::size_t(width);
      for (int e = 0; e < int(epochs.size()); ++e) {
        for (int f = 0; f < num_frames; ++f) {
          if (frame_epoch[std::size_t(f)] != e) continue;
          std::uint16_t* row = view.frames[std::size_t(f)].row_ptr(v);
          const double* electrons = frame_electrons[std::size_t(f)].data() + row0;
          for (int u = 0; u < width; ++u) {
            row[u] = Digitise(electrons[u], sensor, options.noise, gain, black, full_scale, random);
          }
        }
        if (e != texture_epoch) continue;
        std::uint16_t* texture_row = view.texture.row_ptr(v);
        for (int u = 0; u < width; ++u) {
          for (int ch = 0; ch < channels; ++ch) {
            texture_row[u * channels + ch] = Digitise(texture_electrons[std::size_t(ch)][row0 + std::size_t(u)], sensor,
                                                      options.noise, gain, black, full_scale, random);
          }
        }
      }
    }
  });
  for (std::uint8_t f : truth.flags) {
    view.hit_pixels += (f & kTruthHit) != 0;
    view.lit_pixels += (f & kTruthLit) != 0;
    view.shadowed_pixels += (f & kTruthShadowed) != 0;
    view.interfered_pixels += (f & kTruthInterfered) != 0;
  }
  return view;
}

SoloSetup SoloRangefinder(const Rig& rig, const CaptureMetadata& metadata, int rangefinder) {
  const Rangefinder& rf = rig.rangefinders.at(std::size_t(rangefinder));
  SoloSetup solo;
  solo.camera.capture = &metadata.rangefinders.at(std::size_t(rangefinder));
  solo.camera.world_from_camera = rf.world_from_camera;
  solo.camera.camera_from_projector = rf.camera_from_projector;
  solo.camera.focus_distance_mm = rf.convergence_mm;
  solo.camera.reference_exposure_s = rig.timing.exposure_s;
  solo.camera.own_light = 0;
  LightSource light;
  light.world_from_projector = rf.world_from_camera * rf.camera_from_projector;
  light.model = rf.projector;
  light.sequence = &solo.camera.capture->sequence;
  light.reference_distance_mm = rf.convergence_mm;
  solo.lights.push_back(light);
  return solo;
}

double VisibleFraction(const RayScene& scene, const CameraModel& camera, const Rigid3d& world_from_camera, int step) {
  std::int64_t hits = 0, total = 0;
  for (int v = step / 2; v < camera.height; v += step) {
    for (int u = step / 2; u < camera.width; u += step) {
      const Eigen::Vector3d direction = world_from_camera.rotation * camera.PixelToRay(Eigen::Vector2d(u, v));
      hits += scene.Intersect(world_from_camera.translation, direction).hit;
      ++total;
    }
  }
  return total ? double(hits) / double(total) : 0.0;
}

}  // namespace polescan
