// The first stage of a run: split the episodes, fit the standardization and the reference scales
// on the train split (paper section 4, "Data and split"; eqs. 4, 6-7).
//
// Split: a seeded permutation of the retained episodes ("shuffle") or their stored order
// ("index"), then floor(0.70 N) train, floor(0.15 N) calibration, the rest test.
#pragma once

#include <map>
#include <span>
#include <string>
#include <vector>

#include "eval/data/dataset.h"
#include "eval/monitor/empirical.h"
#include "eval/monitor/standardize.h"
#include "eval/monitor/window.h"
#include "eval/protocol/options.h"

namespace pcid::eval {

// The run's data after the split, in standardized coordinates.
struct PreparedData {
  ProposalShape shape;                // d_z, d_a from the data; K, H from the options
  std::vector<Episode> standardized;  // every retained episode, standardized, in dataset order
  std::vector<Episode> raw;           // the same in data units, as read (the physics replays them)
  // PushT's full state with a contact family configured: per episode id, whether transition t
  // (frame t to t + 1) had a contact involving the block in the physics' replay of the episode.
  std::map<std::int64_t, std::vector<bool>> contact;
  std::vector<std::string> split;                        // split name of standardized[i]
  std::vector<const Episode*> train, calibration, test;  // in permutation order
  Standardizer standardizer;
  ReferenceScales scales;
  // With compat.training_transitions = "concatenated": the standardized train episodes joined in
  // id order (id -1), the one pool the predictors' training pairs are drawn from.
  Episode joined_train;
  // The pool of episodes the predictors are trained on: `train`, or the joined one.
  std::vector<const Episode*> TrainingPool() const;
};

// The commands of an episode that are commands of its transitions: every frame's but the last
// (compat.command_frames = "transitions": the T_e commands V^a_p is taken over in eq. 7), or
// every frame's ("all_frames").
Eigen::Ref<const Eigen::MatrixXd> TransitionCommands(const Episode& e, const CompatOptions& compat);

// Means and population stds per coordinate (eq. 4): of the states of every frame of the given
// (training) episodes, and of their transition commands (TransitionCommands).
Standardizer FitStandardizer(std::span<const Episode* const> train, double epsilon,
                             const CompatOptions& compat);

// c^z_p = margin Q^lin_quantile(V^z_p) + eps (eq. 6), c^a_p likewise (eq. 7): V^z_p holds
// ||Delta^p z~_i|| over every standardized training episode and every index where the difference
// is defined, V^a_p likewise over the episode's transition commands; with
// compat.scale_differences = "concatenated", over the train episodes joined in id order instead.
ReferenceScales FitReferenceScales(std::span<const Episode* const> standardized_train,
                                   const ScaleOptions& options, const CompatOptions& compat);

// Splits, standardizes and fits the scales. Throws std::runtime_error when the data are too few
// for a train, calibration and test split.
PreparedData PrepareData(const Dataset& data, const RunOptions& options);

}  // namespace pcid::eval
