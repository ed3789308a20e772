// Synthetic range images for tests and benchmarks of the range bundle, made
// from a rangefinder's models alone (no decoder): a sphere in front of the
// camera on an unlit background, every point exactly on its pixel's ray and
// its projector coordinates exactly the projector's projection of it, with
// every mask reason somewhere in the image. A reader that follows
// format/range-bundle.md can therefore check the geometry of a written
// sample: projecting xyz_mm through the camera model gives the pixel, and
// through camera_from_projector and the projector model gives projector_px.
#pragma once

#include "polescan/bundle/capture_bundle.h"
#include "polescan/bundle/range_bundle.h"

namespace polescan {

// Fills the allocated pixel arrays of `image` (RangeImage::AllocatePixels)
// with the sample scene and updates its counts. Deterministic.
void FillSampleRangeImage(RangeImage* image);

// A range bundle of the sample scene for every rangefinder of `capture`,
// with fixed header, source and provenance (byte-reproducible).
RangeBundle MakeSampleRangeBundle(const CaptureMetadata& capture);

}  // namespace polescan
