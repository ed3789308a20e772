// Oriented clouds sampled from a known surface, standing in for polescan-fuse's
// output in tests and benchmarks of the surface stage: area-uniform points
// with the true normal, Gaussian noise along it, and the holes a rig of
// rangefinders around a standing person leaves.
//
//   const GeneratedBody body = GenerateBody(MedianBody(Sex::kMale));
//   CloudSampling sampling;                        // 0.25 mm noise, seed 1
//   sampling.points = 1500000;                     // the paper's count
//   const PointCloud cloud = SampleOrientedCloud(body.mesh, sampling, UnseenBodyFaces(body.mesh, body.zones));
#pragma once

#include <cstdint>
#include <vector>

#include "polescan/body/body_parts.h"
#include "polescan/mesh/point_cloud.h"
#include "polescan/mesh/triangle_mesh.h"

namespace polescan {

struct CloudSampling {
  long long points = 100000;   // exactly this many
  double noise_mm = 0.25;      // standard deviation along the normal, mm
  std::uint64_t seed = 1;
};

// Points on the faces of `surface` (uniform in area) except those marked in
// skip_faces (empty: none), each with its face's outward normal, a grey
// colour, view 0 and quality 1. The same arguments give the same cloud.
PointCloud SampleOrientedCloud(const TriangleMesh& surface, const CloudSampling& sampling,
                               const std::vector<char>& skip_faces = {});

// Per face of a generated body's mesh: hidden from a rig around the standing
// body. The soles (faces turned down within 30 mm of the floor) and the
// armpits (faces with a vertex in the generator's axillary zone; `zones` holds
// the generator's BodyZone bits per vertex, or is empty). Takes the mesh and
// its zones rather than the generated body, so that the surface library does
// not link the body generator.
std::vector<char> UnseenBodyFaces(const TriangleMesh& mesh, const std::vector<std::uint8_t>& zones);

}  // namespace polescan
