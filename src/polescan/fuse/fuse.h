// polescan-fuse's core: the range images of one capture carried into the
// calibration's world frame and made into one single-layer, oriented,
// coloured cloud (format/cloud.md).
//
// Per rangefinder (in parallel, each deterministic): every valid pixel's
// point goes to the world through the calibration's world_from_camera; its
// normal is the least-squares plane through its range-image neighbours on the
// same surface (depth within max_step_mm), turned towards the camera; points
// with too few such neighbours (isolated pixels and depth-edge "flying
// pixels") or seen at more than max_incidence_deg are dropped. Its quality is
// the product of the incidence cosine, a contrast term and a distance term.
//
// Then the time slots are aligned (sway, sway.h); small fragments of a range
// image that no other rangefinder confirms are dropped; points lying in space that
// another rangefinder saw through are dropped (the free-space test, against
// light of a slot-mate decoded in a shadow and other wrong codes); and
// overlaps are merged into a single layer: on a grid of merge_cell_mm, where points of several views
// share a cell, only the view with the highest quality there keeps its
// points, so the surface is never doubled where views overlap.
//
//   const RangeBundle range = ReadRangeBundle("work/S001/range.h5");
//   const CalibrationFile calibration = ReadCalibration("calibration/S1.json");
//   FuseReport report;
//   const PointCloud cloud = FuseRangeImages(range, "range.h5", calibration, "S1.json", {}, &report);
#pragma once

#include <string>
#include <vector>

#include "polescan/bundle/range_bundle.h"
#include "polescan/geometry/rigid3.h"
#include "polescan/mesh/point_cloud.h"
#include "polescan/rig/calibration.h"

namespace polescan {

struct FuseOptions {
  int normal_window_px = 2;        // neighbours within this many pixels each way fit the normal
  int min_neighbours = 8;          // of (2w+1)^2 - 1; fewer: an isolated or edge pixel, dropped
  double max_step_mm = 4;          // a neighbour farther than this along the camera axis is another surface
  double max_incidence_deg = 80;   // between the normal and the ray
  double merge_cell_mm = 2.0;      // overlap merging grid
  double contrast_full = 0.15;     // contrast at which the contrast term reaches 1
  double distance_full_mm = 1200;  // beyond this distance the distance term falls as (d0 / d)^2
  bool align_slots = true;         // sway correction between time slots (sway.h)
  // Free-space test: a point that another rangefinder saw through (its range
  // image shows surface more than this far behind the point, all around the
  // point's image there) is an outlier (foreign light, a wrong code); 0: off.
  double free_space_margin_mm = 15;
  // Unsupported fragments: a piece of a range image cut off from the rest by
  // depth steps (max_step_mm), smaller than this many pixels, of whose points
  // fewer than min_support have a point of another rangefinder within
  // support_mm, is dropped whole (light of a slot-mate decoded in a shadow
  // floats as such a piece in front of its camera); 0: off.
  int fragment_max_px = 3000;
  double fragment_max_fraction = 0.1;  // ... and smaller than this fraction of its view's points
  double fragment_support_mm = 10;
  double fragment_min_support = 0.1;
  bool merge_overlaps = true;
  bool Check(std::string* why) const;
};

struct FuseViewReport {
  std::string id;
  int time_slot = 0;
  std::int64_t valid = 0;        // range points
  std::int64_t isolated = 0;     // dropped: too few neighbours on the same surface
  std::int64_t grazing = 0;      // dropped: incidence beyond the limit
  std::int64_t unsupported = 0;  // dropped: in a small fragment no other rangefinder confirms
  std::int64_t seen_through = 0; // dropped: in free space another rangefinder saw through
  std::int64_t kept = 0;         // into the merge
  std::int64_t merged_away = 0;  // dropped by the overlap merge (another view was better there)
  std::int64_t output = 0;
};

struct FuseReport {
  std::vector<FuseViewReport> views;
  int reference_slot = 0;                    // the slot whose subject pose frames the cloud (ReferenceTimeSlot, or
                                             // the slot of most points when that one has none); the others align to it
  std::vector<Rigid3d> slot_corrections;     // per slot: corrected_from_measured (identity for the reference)
  std::vector<double> slot_overlap_rms_mm;   // per slot, point-to-plane RMS on overlaps after alignment
  std::int64_t points = 0;
  double seconds = 0, sway_seconds = 0;
};

// InputError when the calibration is of another rig ("<range>: rig_id X, but
// <calibration>: rig_id Y") or lacks a rangefinder of the bundle, and when
// the bundle yields no point at all (an empty cloud is an error, not an
// output).
PointCloud FuseRangeImages(const RangeBundle& range, const std::string& range_name, const CalibrationFile& calibration,
                           const std::string& calibration_name, const FuseOptions& options, FuseReport* report);

}  // namespace polescan
