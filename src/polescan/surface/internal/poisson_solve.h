// The solve of the screened Poisson stage (surface/poisson.cc): on every
// level, coarse to fine, the samples splatted into edge targets and
// screening terms, and f found by conjugate gradients from the coarser
// level's f. Internal to the surface module.
#pragma once

#include <vector>

#include "polescan/surface/internal/poisson_lattice.h"
#include "polescan/surface/poisson.h"

namespace polescan {

// The levels of f, coarse to fine, each with its iso value (the area-weighted
// mean of f at the samples); one SurfaceLevel per level appended to *report
// when given.
std::vector<LatticeLevel> SolveLevels(const PoissonLattice& lattice, const SurfaceOptions& options,
                                      std::vector<SurfaceLevel>* report);

}  // namespace polescan
