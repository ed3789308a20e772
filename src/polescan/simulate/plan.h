// Planning a rig on a nominal body: how much of the body surface the
// rangefinders measure (coverage), and which rangefinders may fire together
// (time slots) without one's projector lighting what another's camera measures.
//
// A rangefinder measures a surface point when its camera sees it and its own
// projector lights it: both unoccluded, inside their fields, and facing them
// at less than a grazing limit. A projector interferes with a camera when it
// lights surface that camera measures.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "polescan/mesh/triangle_mesh.h"
#include "polescan/rig/rig.h"

namespace polescan {

struct PlanOptions {
  double sample_spacing_mm = 4;       // one surface sample per (spacing)^2 of area, area-weighted
  // A camera measures surface it sees at most this obliquely: beyond, pixels
  // foreshorten and lose contrast, and decoders mask them.
  double max_view_angle_deg = 75;
  // A projector lights surface it faces at most this obliquely: beyond, the
  // irradiance (cos of the incidence) falls under 17% and pattern contrast with it.
  double max_incidence_deg = 80;
  double conflict_area_mm2 = 100;     // two rangefinders conflict when the overlap exceeds this area (1 cm^2)
  // Surface on the floor (soles) is excluded from coverage: no scanner sees it.
  // Faces lower than this and facing down count as floor contact.
  double floor_contact_mm = 15;
  bool plan_slots = true;             // false: coverage only
  bool Check(std::string* why) const;
};

// Named surface zones of a body (bit flags per vertex, as the body generator's zones).
struct ZoneName {
  std::uint8_t bit = 0;
  std::string name;  // "chin (submental)", ...
};

struct CoverageRow {
  std::string name;          // "whole body", a zone name
  double area_mm2 = 0;
  double seen_by_1 = 0;      // fraction of the area measured by at least one rangefinder
  double seen_by_2 = 0;      // by at least two
  bool known = true;         // false: a zone the body does not mark (a mesh without zones): area and shares unknown
};

struct SlotSchedule {
  int num_slots = 0;
  std::vector<int> slot_of;  // per rangefinder
  double interference_mm2 = 0;  // measured surface a camera sees under another projector of its slot (each area once)
  double interference_fraction = 0;  // of multiply_lit_mm2 (0 when nothing is lit twice)
  double capture_duration_s = 0;
};

struct PlanReport {
  double floor_contact_area_mm2 = 0;        // soles standing on the floor, left out of coverage
  std::vector<CoverageRow> coverage;        // whole body first, then each zone
  std::vector<CoverageRow> parts;           // per body part (vertex label), when the mesh has labels and names are given
  std::vector<double> measured_area_mm2;    // per rangefinder
  // Per rangefinder: the range points it should deliver, measured area times
  // its pixel density there (focal^2 cos(view angle) / distance^2).
  std::vector<double> expected_points;
  double total_expected_points = 0;
  std::vector<std::vector<double>> overlap_mm2;  // [projector i][camera j]: area camera j measures that projector i lights
  double multiply_lit_mm2 = 0;              // measured surface lit by two projectors or more (what can interfere)
  int min_slots = 0;                        // fewest interference-free slots (0: not searched)
  SlotSchedule best;                        // an interference-free schedule with min_slots
  std::vector<SlotSchedule> fewer;          // the least interfering schedules with min_slots - 1 .. 1 slots
  SlotSchedule rig_schedule;                // the rig description's own slots, evaluated
  std::vector<int> face_coverage;           // per mesh face: how many rangefinders measure it
  std::string Report(const Rig& rig) const;
};

// `vertex_zones` may be empty; `world_from_camera` per rangefinder (nominal or true).
// `part_names[label]` names the body parts of labelled meshes (may be empty).
PlanReport PlanRig(const Rig& rig, const std::vector<Rigid3d>& world_from_camera, const TriangleMesh& body,
                   const std::vector<std::uint8_t>& vertex_zones, const std::vector<ZoneName>& zones,
                   const PlanOptions& options = {}, const std::vector<std::string>& part_names = {});

// Orthographic views of the body from the front, left, back and right,
// coloured by coverage: red unmeasured, amber one rangefinder, green two or
// more; written as PNG.
void WriteCoverageImage(const std::string& path, const TriangleMesh& body, const std::vector<int>& face_coverage,
                        double pixel_mm = 2.5);

}  // namespace polescan
