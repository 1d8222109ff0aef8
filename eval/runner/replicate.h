// `pcid replicate`: the replication study of the paper's Table 3 (detection
// results). A hypotheses file (TOML, see
// configs/replication.toml) declares readings of the paper -- the default (its text), each
// compatibility switch alone, combinations, rho grids, the paper's networks -- each as config
// overrides on a base config; every hypothesis runs for several seeds into one database, each run
// labelled with the hypothesis' name, two runs at a time; the replication report is then written
// from the database alone (reports/replication.h).
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "eval/config/config.h"

namespace pcid::eval {

struct Hypothesis {
  std::string name;         // the runs' label
  std::string description;  // what reading of the paper it is
  std::string config;       // a config file this hypothesis starts from instead of the base ("")
  ConfigOverrides overrides;
  std::vector<std::uint64_t> seeds;  // empty: the study's seeds
};

struct ReplicationStudy {
  std::vector<std::uint64_t> seeds = {0, 1, 2, 3, 4};
  std::vector<Hypothesis> hypotheses;
};

// Reads a hypotheses file; ConfigError naming the file and the entry on anything malformed
// (every override is validated against the base config at once).
ReplicationStudy LoadReplicationStudy(const std::string& path, const Config& base);

// Runs every (hypothesis, seed) that `db` does not already hold as a complete run with that
// label and seed, so that an interrupted study continues where it stopped. `only` (names) limits
// the hypotheses. Returns the number of runs made.
std::int64_t RunReplicationStudy(const ReplicationStudy& study, const Config& base,
                                 const std::vector<std::string>& only, std::ostream& log);

}  // namespace pcid::eval
