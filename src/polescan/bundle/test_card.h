// A test card: the pattern stack a rangefinder would record of a flat matte
// screen square to its camera at a given distance, noise-free. It is not the
// capture simulator (src/polescan/simulate): no body, no shadows, no sensor
// model. It makes small, exactly known bundles for format fixtures, examples
// and I/O tests.
#pragma once

#include "polescan/bundle/capture_bundle.h"

namespace polescan {

struct TestCardOptions {
  double distance_mm = 1000;  // screen distance along the camera's optical axis
  double ambient = 0.04;      // ambient light, fraction of full scale
  double lit = 0.80;          // a lit stripe on the brightest part of the screen, fraction of full scale
};

// One frame of the rangefinder's sequence, at its bit depth (T = uint8_t for
// 8-bit stacks, uint16_t otherwise).
template <typename T>
Image<T> RenderTestCardFrame(const RangefinderCapture& rangefinder, int frame, const TestCardOptions& options = {});
// The texture under white light (1 or 3 channels).
template <typename T>
Image<T> RenderTestCardTexture(const RangefinderCapture& rangefinder, const TestCardOptions& options = {});

// Writes every frame and texture of every rangefinder of `metadata` as test
// cards and commits the bundle.
void WriteTestCardBundle(const std::string& path, const CaptureMetadata& metadata,
                         const CaptureWriterOptions& writer_options = {}, const TestCardOptions& options = {});

}  // namespace polescan
