// eval's names for the seeded generators of stats/random.h.
#pragma once

#include "stats/random.h"

namespace pcid::eval {
using stats::DeriveSeed;
using stats::Rng;
using stats::Tag;
}  // namespace pcid::eval
