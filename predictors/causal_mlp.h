// Horizon-causal masks for the variable-horizon direct predictor (the family phi_l of the
// paper's eq. 1): an Mlp that maps (z~_0, a~_0, .., a~_{K-1}) to K blocks of d_z outputs, block
// h - 1 the increment phi_h(z~_0, a~_{0:h-1}) - z~_0, whose block h - 1 may depend on z~_0 and the
// first h commands only.
//
// The structure is MADE's (masked autoencoder) degree rule on an ordinary Mlp (mlp.h):
//
//   input degrees    z~_0 coordinates: 0;   a~_i coordinates: i + 1          (i = 0..K-1)
//   hidden degrees   unit j of a layer of width W: 1 + floor(K j^2 / W^2), in [1, K] (crowded
//                    at short horizons, where the predictions need the most)
//   output degrees   block h - 1 (the h-step prediction): h                  (h = 1..K)
//
// and a weight from a unit of degree m' to a unit of degree m is free iff m' <= m (for the
// outputs: m' <= h, on the hidden layer and on the linear path alike); biases are free. Every
// other weight is structurally zero. Then output block h - 1 is a function of the inputs of
// degree <= h only, i.e. of z~_0 and a~_0..a~_{h-1}: phi_h(z, a_{0:h-1}) is read off one call with
// any values (e.g. zeros) in the commands after a~_{h-1}, and the same network answers every
// horizon 1..K. The mask is a function of the architecture and the shape, so a network is stored
// as a plain Mlp and checked (IsHorizonCausal) when loaded.
#pragma once

#include <cstdint>
#include <vector>

#include "predictors/mlp.h"

namespace pcid::predictors {

struct HorizonLayout {
  int state_dim = 2;    // d_z
  int command_dim = 2;  // d_a
  int horizon = 32;     // K
  int inputs() const { return state_dim + horizon * command_dim; }
  int outputs() const { return horizon * state_dim; }
};

// One entry per parameter of `mlp` (its flat theta layout): 1 where the weight is free, 0 where
// the causal structure holds it at zero. Throws std::invalid_argument when the network's inputs
// or outputs are not the layout's.
std::vector<std::uint8_t> HorizonCausalMask(const Mlp& mlp, const HorizonLayout& layout);

// True when every structurally-zero entry of theta is zero, so that output block h - 1 depends on
// z~_0 and a~_{0:h-1} only. False also for a network of the wrong shape.
bool IsHorizonCausal(const Mlp& mlp, const std::vector<double>& theta, const HorizonLayout& layout);

}  // namespace pcid::predictors
