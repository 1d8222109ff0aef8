// The run configuration. `configs/pusht.toml` spells out every key with the paper's values; a key
// not given takes the default written here (the same values). Unknown keys and out-of-range values
// are errors (ConfigError) that name the file and the key.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "eval/dataset.h"
#include "eval/simulator.h"
#include "predictors/fit.h"
#include "predictors/plant_fit.h"

namespace pcid::eval {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SplitConfig {
  std::string order =
      "shuffle";              // "shuffle": seeded permutation of episode ids; "index": as stored
  double train = 0.70;        // floor(train N) train episodes
  double calibration = 0.15;  // floor(calibration N) calibration episodes; the rest test
};

struct ScoreConfig {
  double epsilon = 1e-6;    // standardization and scale offset (eq. 1, 4, 5)
  double margin = 1.25;     // reference-scale margin over the quantile (eq. 4, 5)
  double quantile = 0.995;  // reference-scale quantile level (eq. 4, 5)
  double pair_eta = 0.1;    // eta = pair_eta * c^z_1 for r_pair (appendix B)
};

struct ProtocolConfig {
  std::string name = "fixed";              // "fixed" | "rerun"
  std::int64_t calibration_windows = 600;  // B, drawn from calibration episodes
  std::int64_t nominal_windows = 700;      // nominal test windows (negatives)
  std::int64_t windows_per_cell = 175;     // windows per (family, rho) cell
  std::vector<double> rho = {0.5, 1.0, 1.5, 2.0, 2.5};
  std::vector<std::string> families = {"pulse", "delay", "compress", "rotate", "reorder", "shift"};
};

// One learned predictor: its network and how Ceres fits it.
struct PredictorConfig {
  std::int64_t samples = 8192;  // training samples drawn (episode-uniform, then index-uniform)
  std::vector<int> hidden = {32};
  std::string activation = "tanh";  // "tanh" | "silu"
  bool linear_skip = true;          // a linear input-to-output path beside the hidden layers
  predictors::FitOptions fit;
};

struct ChannelConfig {
  double lambda = 0.03;         // spread floor in e^sr (eq. 12)
  double spread_margin = 1.20;  // c_sr = 1.20 Q_0.995(V_sr) + eps (eq. 13)
  double spread_quantile = 0.995;
  std::int64_t spread_calibration_windows = 600;  // B_sr
};

struct TriggerConfig {
  std::string score = "d_max";  // any channel
  double level = 0.95;          // k = 1 + ceil(level (B - 1)), tau = d_(k) over calibration windows
};

struct IntervalConfig {
  std::int64_t replicates = 2000;  // cluster-bootstrap replicates over test episodes
  double level = 0.95;
};

struct Config {
  std::uint64_t seed = 0;
  std::string db = "results.sqlite";
  std::string data;  // empty: the embedded simulator; else a .zarr directory or .csv file
  LoadOptions load;  // [data] keys other than path
  std::uint64_t simulator_seed = 0;
  SimulatorOptions simulator;
  SplitConfig split;
  ScoreConfig scores;
  ProtocolConfig protocol;
  std::int64_t ensemble_members = 5;  // M
  PredictorConfig ensemble = [] {     // f_m(z~_i, a~_i) -> Delta z~
    PredictorConfig p;
    p.hidden = {16};
    return p;
  }();
  PredictorConfig history = [] {  // (z~_{i-3..i}, a~_{i-4..i-1}, a~_i) -> Delta z~
    PredictorConfig p;
    p.hidden = {16};
    return p;
  }();
  PredictorConfig direct = [] {  // (z~_0, a~_{0..31}) -> z~_{1..32} - z~_0
    PredictorConfig p;
    p.samples = 4096;
    p.hidden = {32};
    p.fit.minimizer = "lbfgs";
    p.fit.max_iterations = 300;
    return p;
  }();
  predictors::PlantFitOptions plant;  // grey-box PD plant
  ChannelConfig channels;
  TriggerConfig trigger;
  std::int64_t rollout_windows = 700;  // test windows for rollout RMSE_K
  IntervalConfig intervals;
  int num_threads = 2;    // fits and scoring run on this many threads
  std::string model_out;  // where to save the fitted models ("" = beside the db)
};

// Every channel a run writes, in the order reports list them.
const std::vector<std::string>& ChannelNames();

// Parses TOML text; `where` names the source in errors. Validates the result.
Config ParseConfig(const std::string& toml_text, const std::string& where);
Config LoadConfigFile(const std::string& path);
// Checks every range; throws ConfigError naming `where` and the key.
void ValidateConfig(const Config& config, const std::string& where);
// The effective configuration as TOML; ParseConfig(ToToml(c)) == c.
std::string ToToml(const Config& config);

}  // namespace pcid::eval
