// The PushT pusher as a physical plant: a kinematic point driven toward its position goal by a PD
// law, integrated by semi-implicit Euler at a fixed substep inside each control period:
//   v <- v + (k_p (a - x) - k_v v) dt,   x <- x + v dt,   repeated `substeps` times per command,
// with dt = 1 / (control_hz * substeps). With the defaults (10 Hz control, ten 100 Hz substeps)
// this is the law PushT's environment applies to each position goal. Templated on the scalar so
// that the same code runs the embedded simulator and Ceres' automatic differentiation of the plant
// residual.
#pragma once

#include <Eigen/Core>

namespace pcid::predictors {

struct PdPlantOptions {
  double control_hz = 10.0;  // commands per second
  int substeps = 10;         // integration substeps per command (100 Hz by default)
  bool operator==(const PdPlantOptions&) const = default;
};

// Advances position x and velocity v through one control period under goal a.
template <typename T>
void PdPlantStep(const T& kp, const T& kv, const PdPlantOptions& options,
                 const Eigen::Matrix<T, 2, 1>& a, Eigen::Matrix<T, 2, 1>& x,
                 Eigen::Matrix<T, 2, 1>& v) {
  const T dt = T(1.0 / (options.control_hz * options.substeps));
  for (int s = 0; s < options.substeps; ++s) {
    v += (kp * (a - x) - kv * v) * dt;
    x += v * dt;
  }
}

}  // namespace pcid::predictors
