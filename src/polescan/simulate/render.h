// Image formation of one rangefinder camera: every frame of its pattern
// sequence and its texture, as a real sensor would record them.
//
// For each pixel, the camera ray (with lens distortion) hits the subject; every
// projector active in the time slot lights the point unless it is shadowed or
// faces away, with Lambertian incidence and inverse-square falloff. What a
// frame shows is the projected pattern blurred, in projector coordinates, by
//   sigma^2 = projector_blur^2 + (camera_psf^2 + defocus(z)^2 + 1/12) |dc/dpixel|^2
// (the last term integrates the pattern over the pixel's footprint), and on
// skin a fraction of the light re-emerges after subsurface scattering, blurred
// by subsurface_mm along the surface; the lens's veiling glare spreads a
// fraction of each image widely. Sensor: shot noise (Poisson), read noise,
// black level, quantisation to the camera's bit depth, saturation.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "polescan/bundle/capture_bundle.h"
#include "polescan/bundle/truth_bundle.h"
#include "polescan/simulate/ray_scene.h"
#include "polescan/simulate/subject.h"

namespace polescan {

struct SensorOptions {
  // Matched to the kamino410 captures' noise (docs/simulator.md): sigma 0.55%
  // of full scale at 10% of it and 1.2% at half of it.
  double full_well_e = 4000;          // electrons at saturation (shot noise)
  double read_noise_e = 8;            // RMS read noise, electrons
  double black_level_fraction = 0.008;  // offset added before quantisation, fraction of full scale (2 DN at 8 bits)
  bool shot_noise = true;             // photon (Poisson) noise
  bool read_noise = true;
  bool Check(std::string* why) const;
};

struct LightOptions {
  // Signal of albedo 1 lit by the rangefinder's own projector at its
  // convergence distance, normal incidence, in a white frame: fraction of full scale.
  double pattern_white_level = 0.70;
  double ambient_level = 0.03;   // room light on albedo 1 during a pattern frame, fraction of full scale
  double texture_level = 0.75;   // texture image: albedo 1 under the white texture light, fraction of full scale
  bool vignetting = true;        // natural cos^4 fall-off towards the image corners
  bool Check(std::string* why) const;
};

struct BlurOptions {
  double slit_blur_px = 2.25;       // a laser slit scanner's stripe-edge sigma, its pixels: the laser line's width (the paper's scanner: 1.5 mm at 1 m, FWHM 3.5 mm)
  double projector_blur_px = 0.6;   // a projector's (DLP, LCD) stripe-edge sigma, projector pixels: its defocus and optics
  double camera_psf_px = 0.8;      // lens point-spread sigma at focus, camera pixels
  double aperture_mm = 2.1;         // lens aperture diameter for defocus (a 6 mm lens at f/2.8); focus at the convergence distance
  double subsurface_mm = 1.0;       // skin: sigma of the subsurface spread along the surface, mm (0 = off)
  double subsurface_fraction = 0.3; // skin: fraction of the reflected light that emerges after subsurface scattering
  // Projector blur, camera blur and glare are matched to the kamino410
  // captures (docs/simulator.md, ctest -R simulate/optics).
  // Veiling glare of the camera's lens: this fraction of the light reaching
  // the sensor is spread by a wide Gaussian whose sigma is
  // glare_sigma_fraction of the image's width (scatter in the lens and the
  // camera body, an angle, hence a share of the field) instead of the
  // point-spread core. It fills in the dark stripes of patterns finer than
  // its width and the dark patches next to bright ones. 0: off.
  double glare_fraction = 0.22;
  double glare_sigma_fraction = 0.195;
  bool Check(std::string* why) const;
};

struct RenderOptions {
  SensorOptions sensor;
  LightOptions light;
  BlurOptions blur;
  bool noise = true;  // false: no shot or read noise at all
  bool Check(std::string* why) const;
};

// A projector lighting the scene during a time slot.
struct LightSource {
  Rigid3d world_from_projector;     // true pose
  ProjectorModel model;
  const PatternSequence* sequence = nullptr;  // what it shows, frame by frame
  double reference_distance_mm = 1000;        // irradiance is normalised at this distance
};

struct CameraSetup {
  const RangefinderCapture* capture = nullptr;  // camera model, bit depth, sequence, exposures (as in the bundle)
  Rigid3d world_from_camera;                    // true pose
  Rigid3d camera_from_projector;                // true
  int own_light = -1;                           // index of its own projector among the lights
  double focus_distance_mm = 1000;
  double reference_exposure_s = 0.015;          // exposure at which the light levels hold
};

struct RenderedView {
  std::vector<ImageU16> frames;  // one per frame of the sequence, samples at the camera's bit depth
  ImageU16 texture;              // 1 or 3 channels
  RangefinderTruth truth;
  std::int64_t hit_pixels = 0, lit_pixels = 0, shadowed_pixels = 0, interfered_pixels = 0;
};

// `subject_from_world` per frame (the subject's sway); `texture_subject_from_world`
// for the texture and the truth. Deterministic for a seed at any thread count.
RenderedView RenderCamera(const RayScene& scene, const Subject& subject, const CameraSetup& camera,
                          const std::vector<LightSource>& lights, const std::vector<Rigid3d>& subject_from_world,
                          const Rigid3d& texture_subject_from_world, const RenderOptions& options, std::uint64_t seed);

// One rangefinder of a rig alone at its nominal pose, lit only by its own
// projector: the setup of single-view tests and figures. `metadata` must
// outlive the result (the camera points at its rangefinder).
struct SoloSetup {
  CameraSetup camera;
  std::vector<LightSource> lights;
};
SoloSetup SoloRangefinder(const Rig& rig, const CaptureMetadata& metadata, int rangefinder);

// Fraction of a camera's pixels (sampled every `step` pixels) whose rays hit the subject.
double VisibleFraction(const RayScene& scene, const CameraModel& camera, const Rigid3d& world_from_camera, int step);

// The blurred pattern a frame shows at projector coordinate `coordinate` (on
// the frame's axis) with blur sigma (projector pixels): 0 dark .. 1 fully lit.
// Exposed for tests.
double BlurredPattern(const FrameSpec& frame, const PatternSequence& sequence, const ProjectorModel& projector,
                      double coordinate, double sigma);

}  // namespace polescan
