// A sweep directory and its tasks: the expansion of a sweep file written out as one config per
// task, one SQLite shard per task (never one file shared by tasks), the tasks run locally or as
// one Slurm job array, and their status.
//
//   DIR/sweep.toml              the sweep file as given (its [slurm] table is reused)
//   DIR/plan.md                 the expansion (`pcid sweep plan`)
//   DIR/tasks/task-<i>.toml     run i's effective config, read by the task
//   DIR/shards/task-<i>.sqlite  run i's rows; task-<i>.model.json its models; task-<i>.lock held
//                               while the task runs
//   DIR/logs/                   one log per task attempt
//   DIR/sweep.sbatch, DIR/jobs.tsv   the job-array script and the jobs submitted
//
// A task finds its shard complete (nothing to do), holding a run that failed or whose process
// died (it is resumed from its last committed stage, with the rows an uninterrupted run gives),
// or absent (the run starts). So any task can be run again, alone, at any time.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "eval/runner/sweep.h"

namespace pcid::eval {

std::string TaskConfigPath(const std::string& dir, int task);
std::string ShardPath(const std::string& dir, int task);

// Writes the sweep's tasks into DIR (created if needed), or checks that DIR already holds the
// same expansion (a different one is an error: use another DIR). Returns DIR as an absolute path.
std::string PrepareSweepDir(const Sweep& sweep, const std::string& dir);
// The number of tasks DIR holds; ConfigError if it holds no sweep.
int SweepTaskCount(const std::string& dir);
// The [slurm] table of the sweep file stored in DIR.
SlurmOptions StoredSlurmOptions(const std::string& dir);

// The job-array script for every task of DIR; `pcid` is the binary the tasks run.
std::string SbatchScript(const std::string& dir, const SlurmOptions& slurm,
                         const std::string& pcid);
// Writes DIR/sweep.sbatch; returns its path.
std::string WriteSbatchScript(const std::string& dir, const SlurmOptions& slurm,
                              const std::string& pcid);
// Submits DIR/sweep.sbatch for `tasks` (all when empty) with sbatch, records the job in
// DIR/jobs.tsv and returns its id. Throws with sbatch's message when it fails.
std::string SubmitSweep(const std::string& dir, const std::vector<int>& tasks,
                        const SlurmOptions& slurm);

struct TaskOptions {
  int threads = 0;      // fit threads (0: the config's); rows do not depend on it
  std::string scratch;  // a local directory to write the shard in, copied back at the end
};

// `pcid sweep task DIR I`: makes, resumes or finds complete task I's run in its shard; returns
// the run id. Refuses while another process runs the task. Exceptions as `pcid run`'s.
std::int64_t RunSweepTask(const std::string& dir, int task, const TaskOptions& options,
                          std::ostream& log);

// `pcid sweep local`: runs `tasks` (all when empty) of DIR, `jobs` at a time, each as its own
// `pcid sweep task` process (log in DIR/logs/local-task-<i>.out); tasks already done are not run
// again. Progress goes to `log`. Returns the number of tasks not done at the end.
int RunSweepLocal(const std::string& dir, const std::vector<int>& tasks, int jobs,
                  const std::string& pcid, std::ostream& log);

// One task's state: "done", "failed", "running", "pending" (queued in Slurm) or "missing".
struct TaskStatus {
  int task = 0;
  std::string state, label, detail;
  std::uint64_t seed = 0;
};
// Reads every shard (read only) and, where DIR records Slurm jobs and squeue answers, the queue.
std::vector<TaskStatus> SweepStatus(const std::string& dir);
// The table of `pcid sweep status`, with the commands that resubmit and merge.
void PrintSweepStatus(const std::string& dir, const std::vector<TaskStatus>& status,
                      std::ostream& out);

// The shards of DIR that exist, in task order.
std::vector<std::string> SweepShards(const std::string& dir);

}  // namespace pcid::eval
