#!/usr/bin/env bash
# The paper's networks (configs/pusht_paper_arch.toml: 5 x (4 x 256 SiLU) ensemble members,
# 4 x 256 SiLU history, 5 x 384 SiLU direct) on the real PushT replay: the whole run -- every
# predictor fitted to convergence, scoring, intervals -- against a 20-minute wall-time bound and
# the ensemble rollout target, with the same checks as bench/pusht_targets.sh.
# Usage: bench/paper_arch.sh [BUILD_DIR] [DATA_DIR]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
PCID_TARGET_WALL=${PCID_TARGET_WALL:-1200} exec bash "$root/bench/pusht_targets.sh" "${1:-build}" \
  "${2:-${PCID_DATA_DIR:-$root/../shared/data/pusht}}" "$root/configs/pusht_paper_arch.toml"
