// Body part ids: the vertex labels of generated meshes (TriangleMesh::vertex_labels),
// left and right separate. Left is +Y (the subject faces +X).
#pragma once

#include <string>
#include <vector>

namespace polescan {

enum BodyPart : int {
  kPartHead = 0,
  kPartNeck = 1,
  kPartTorso = 2,
  kPartUpperArmLeft = 3,
  kPartUpperArmRight = 4,
  kPartForearmLeft = 5,
  kPartForearmRight = 6,
  kPartHandLeft = 7,
  kPartHandRight = 8,
  kPartThighLeft = 9,
  kPartThighRight = 10,
  kPartShankLeft = 11,
  kPartShankRight = 12,
  kPartFootLeft = 13,
  kPartFootRight = 14,
  kNumBodyParts = 15,
};

// "head", "neck", "torso", "upper_arm_left", ..., "foot_right"; index = id.
const std::vector<std::string>& BodyPartNames();
// InputError for an unknown name.
BodyPart BodyPartFromName(const std::string& name);

// Per-vertex zone bits (GeneratedBody::zones): regions a multi-view scanner
// sees badly, where the paper places extra viewpoints.
enum BodyZone : unsigned char {
  kZoneSubmental = 1,  // under the chin
  kZoneAxillary = 2,   // armpits
  kZoneGroin = 4,      // crotch and inner thighs next to it
};

}  // namespace polescan
