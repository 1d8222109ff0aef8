// The proposing policy of the closed-loop protocol: nearest-neighbour action chunks over the train
// episodes of PushT's full-state configuration (pusher x, y, block x, y, angle; commands are the
// pusher's position goals).
//
// Given an observed state o, the policy finds the train frame t whose state is nearest to o in the
// feature space
//
//   phi(z) = [p_x / s_p, p_y / s_p, b_x / s_b, b_y / s_b, cos(theta), sin(theta)]
//
// (s_p, s_b the train standard deviations of the pusher's and the block's coordinates, pooled over
// x and y; the angle enters through its unit vector, so 0 and 2 pi are one angle) and returns the
// demonstrator's next H commands from that frame, carried to the current pusher position:
//
//   c_k = o_p + (a_{t+k} - z_{t,p}),  k = 0 .. H - 1      (a_{t+k} = the episode's last command
//                                                          past its end)
//
// Why this class: it needs no fit beyond the index, it is deterministic (ties go to the first
// frame in episode order), its chunks are demonstrator commands (so proposals stay on the data's
// manifold in distribution and leave it under shift, which is what the monitors are judged on),
// and it is what a diffusion or ACT policy approximates with a learned model. Averaging the chunks
// of several neighbours, weighting the pusher or the angle more, and absolute instead of
// pusher-relative commands all succeeded less often on the real replay. It does not
// generalise beyond the demonstrations' states, and it knows nothing of contact: a chunk is
// executed open loop for n_exec steps whatever the block does.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "eval/data/dataset.h"

namespace pcid::eval {

class NearestChunkPolicy {
 public:
  // Indexes every frame of `train` (states of 5 columns, commands of 2) that starts a chunk; throws
  // std::invalid_argument for another layout, chunk < 1 or no frame.
  NearestChunkPolicy(const std::vector<Episode>& train, int chunk);

  // The chunk for observed state `observed` (5 numbers, data units): chunk x 2 commands.
  Eigen::MatrixXd Propose(const Eigen::Ref<const Eigen::VectorXd>& observed) const;

  int chunk() const { return chunk_; }
  Eigen::Index frames() const { return features_.rows(); }

 private:
  Eigen::RowVectorXd Features(const Eigen::Ref<const Eigen::VectorXd>& z) const;

  int chunk_;
  double pusher_scale_ = 1.0, block_scale_ = 1.0;
  Eigen::MatrixXd features_;             // frames x 6
  std::vector<Eigen::MatrixXd> chunks_;  // per frame: chunk x 2 offsets a_{t+k} - z_{t,p}
};

}  // namespace pcid::eval
