// One rangefinder of a rig alone, lit only by its own projector, looking at a
// mesh (a wall, an ellipsoid): the scene of the single-view accuracy tests.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "polescan/bundle/capture_bundle.h"
#include "polescan/rig/rig.h"
#include "polescan/simulate/ray_scene.h"
#include "polescan/simulate/render.h"
#include "polescan/simulate/subject.h"

namespace polescan::testing {

struct SoloView {
  Rig rig;
  CaptureMetadata metadata;
  int index = -1;  // of the rangefinder
  std::unique_ptr<Subject> subject;
  std::unique_ptr<RayScene> scene;
  SoloSetup solo;  // points into metadata: a SoloView is never moved (held by unique_ptr)
  RenderedView view;
  const Rangefinder& rangefinder() const { return rig.rangefinders[std::size_t(index)]; }
  // The rendered frames as one stack, frames x rows x columns.
  std::vector<std::uint16_t> Stack() const {
    std::vector<std::uint16_t> stack;
    for (const ImageU16& frame : view.frames) stack.insert(stack.end(), frame.data.begin(), frame.data.end());
    return stack;
  }
};

// Renders rangefinder `id` of datasets/rigs/<rig_name>.json looking at `mesh`
// (skin-like when `skin`: subsurface scattering on), the subject still, with
// `options`; `bit_depth` > 0 overrides the camera's.
inline std::unique_ptr<SoloView> RenderSoloView(const Rig& rig, const std::string& id, const TriangleMesh& mesh,
                                                bool skin, const RenderOptions& options, std::uint64_t seed = 11,
                                                int bit_depth = 0) {
  auto v = std::make_unique<SoloView>();
  v->rig = rig;
  CaptureHeader header;
  header.created_utc = "2026-01-01T00:00:00Z";
  header.writer = "polescan tests";
  header.subject_id = "scene";
  header.session_id = "s";
  v->metadata = MakeCaptureMetadata(v->rig, header, Provenance::ForTool("polescan tests"));
  v->index = v->rig.FindRangefinder(id);
  if (bit_depth > 0) v->metadata.rangefinders[std::size_t(v->index)].bit_depth = bit_depth;
  SkinOptions surface;
  surface.subsurface = skin;
  v->subject = MakeSkinSubject(mesh, surface, "scene");
  v->scene = std::make_unique<RayScene>(v->subject->mesh());
  v->solo = SoloRangefinder(v->rig, v->metadata, v->index);
  const std::vector<Rigid3d> still(std::size_t(v->rig.sequence.num_frames()));
  v->view = RenderCamera(*v->scene, *v->subject, v->solo.camera, v->solo.lights, still, Rigid3d(), options, seed);
  return v;
}

// The same for the rig datasets/rigs/<rig_name>.json.
inline std::unique_ptr<SoloView> RenderSoloView(const std::string& rig_name, const std::string& id,
                                                const TriangleMesh& mesh, bool skin, const RenderOptions& options,
                                                std::uint64_t seed = 11, int bit_depth = 0) {
  return RenderSoloView(LoadRig(std::string(POLESCAN_SOURCE_DIR) + "/datasets/rigs/" + rig_name + ".json"), id, mesh,
                        skin, options, seed, bit_depth);
}

}  // namespace polescan::testing
