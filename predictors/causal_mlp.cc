#include "predictors/causal_mlp.h"

#include <stdexcept>

namespace pcid::predictors {
namespace {

std::vector<int> InputDegrees(const HorizonLayout& s) {
  std::vector<int> d(static_cast<std::size_t>(s.inputs()), 0);
  for (int i = 0; i < s.horizon; ++i) {
    for (int c = 0; c < s.command_dim; ++c) {
      d[static_cast<std::size_t>(s.state_dim + i * s.command_dim + c)] = i + 1;
    }
  }
  return d;
}

// 1 + floor(K j^2 / W^2), in integers: degrees crowd at short horizons, where the K-step
// predictions need the most (the unknown initial velocity matters most in the first steps).
std::vector<int> HiddenDegrees(int width, int horizon) {
  std::vector<int> d(static_cast<std::size_t>(width));
  const long long w2 = static_cast<long long>(width) * width;
  for (int j = 0; j < width; ++j) {
    d[static_cast<std::size_t>(j)] =
        1 + static_cast<int>(static_cast<long long>(j) * j * horizon / w2);
  }
  return d;
}

std::vector<int> OutputDegrees(const HorizonLayout& s) {
  std::vector<int> d(static_cast<std::size_t>(s.outputs()));
  for (int o = 0; o < s.outputs(); ++o) d[static_cast<std::size_t>(o)] = o / s.state_dim + 1;
  return d;
}

// Marks the weights of an out x in matrix (column-major at `offset`) that connect a unit of
// degree m' (column) to a unit of degree m (row) with m' > m as structurally zero.
void MaskMatrix(const std::vector<int>& from, const std::vector<int>& to, int offset,
                std::vector<std::uint8_t>& mask) {
  const auto rows = static_cast<int>(to.size());
  for (std::size_t c = 0; c < from.size(); ++c) {
    for (int r = 0; r < rows; ++r) {
      if (from[c] > to[static_cast<std::size_t>(r)]) {
        mask[static_cast<std::size_t>(offset + static_cast<int>(c) * rows + r)] = 0;
      }
    }
  }
}

}  // namespace

std::vector<std::uint8_t> HorizonCausalMask(const Mlp& mlp, const HorizonLayout& layout) {
  const MlpArchitecture& a = mlp.architecture();
  if (a.inputs != layout.inputs() || a.outputs != layout.outputs()) {
    throw std::invalid_argument(
        "HorizonCausalMask: the network must map d_z + K d_a inputs to K d_z outputs");
  }
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(mlp.num_parameters()), 1);
  const std::vector<int> in = InputDegrees(layout), out = OutputDegrees(layout);
  std::vector<int> prev = in;
  const std::vector<Mlp::Layer>& layers = mlp.layers();
  for (std::size_t l = 0; l < layers.size(); ++l) {
    const std::vector<int> next =
        l + 1 == layers.size() ? out : HiddenDegrees(layers[l].out, layout.horizon);
    MaskMatrix(prev, next, layers[l].w_offset, mask);
    prev = next;
  }
  if (mlp.skip_offset() >= 0) MaskMatrix(in, out, mlp.skip_offset(), mask);
  return mask;
}

bool IsHorizonCausal(const Mlp& mlp, const std::vector<double>& theta,
                     const HorizonLayout& layout) {
  const MlpArchitecture& a = mlp.architecture();
  if (a.inputs != layout.inputs() || a.outputs != layout.outputs() ||
      static_cast<int>(theta.size()) != mlp.num_parameters()) {
    return false;
  }
  const std::vector<std::uint8_t> mask = HorizonCausalMask(mlp, layout);
  for (std::size_t i = 0; i < mask.size(); ++i) {
    if (!mask[i] && theta[i] != 0.0) return false;
  }
  return true;
}

}  // namespace pcid::predictors
