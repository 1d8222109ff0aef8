#include "eval/runner/sweep_tasks.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <ostream>
#include <sstream>
#include <thread>

#include "db/queries.h"
#include "db/results_store.h"
#include "db/schema.h"
#include "eval/protocol/interrupt.h"
#include "eval/runner/run_lifecycle.h"

extern char** environ;

namespace pcid::eval {
namespace {

namespace fs = std::filesystem;

std::string Absolute(const std::string& dir) {
  return fs::absolute(fs::path(dir)).lexically_normal().string();
}

std::string TaskFile(const std::string& dir, const char* sub, int task, const char* ext) {
  return (fs::path(dir) / sub / ("task-" + std::to_string(task) + ext)).string();
}

std::string ModelFile(const std::string& dir, int task) {
  return TaskFile(dir, "shards", task, ".model.json");
}
std::string LockFile(const std::string& dir, int task) {
  return TaskFile(dir, "shards", task, ".lock");
}
std::string LocalLog(const std::string& dir, int task) {
  return (fs::path(dir) / "logs" / ("local-task-" + std::to_string(task) + ".out")).string();
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot read");
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// Written to a temporary file and renamed, so a reader never sees half a file.
void WriteText(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    out << text;
    if (!out.flush()) throw std::runtime_error(tmp + ": cannot write");
  }
  fs::rename(tmp, path);
}

// The task's config with its shard and model file in `dir`.
Config TaskConfig(const std::string& dir, int task) {
  Config c = LoadConfigFile(TaskConfigPath(dir, task));
  c.db = ShardPath(dir, task);
  c.model_out = ModelFile(dir, task);
  return c;
}

// "0,3,5-7".
std::string CompactList(const std::vector<int>& tasks) {
  std::string out;
  for (std::size_t i = 0; i < tasks.size();) {
    std::size_t j = i;
    while (j + 1 < tasks.size() && tasks[j + 1] == tasks[j] + 1) ++j;
    if (!out.empty()) out += ',';  // piecewise, as RunCommand's (GCC 12's false -Wrestrict)
    out += std::to_string(tasks[i]);
    if (j > i) {
      out += '-';
      out += std::to_string(tasks[j]);
    }
    i = j + 1;
  }
  return out;
}

std::string ShellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

CommandResult RunCommand(const std::vector<std::string>& argv) {
  std::string cmd;
  for (const std::string& a : argv) {  // appended piecewise: GCC 12 reports a false -Wrestrict
    if (!cmd.empty()) cmd += ' ';      // on `(... ? "" : " ") + std::string` once inlined here
    cmd += ShellQuote(a);
  }
  CommandResult r;
  FILE* pipe = popen((cmd + " 2>&1").c_str(), "r");
  if (!pipe) return r;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, pipe)) > 0;) r.output.append(buf, n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// ---- the shard of a task --------------------------------------------------------------------

// Held while a task runs: an exclusive flock on DIR/shards/task-<i>.lock, released by the
// kernel when the process ends however it ends. Retries a few seconds (status probes take it
// shared for an instant).
class TaskLock {
 public:
  TaskLock(const std::string& path, int task) {
    fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) throw std::runtime_error(path + ": cannot open: " + std::strerror(errno));
    for (int attempt = 0; ::flock(fd_, LOCK_EX | LOCK_NB) != 0; ++attempt) {
      if (errno != EWOULDBLOCK || attempt >= 50) {
        ::close(fd_);
        throw std::runtime_error("task " + std::to_string(task) +
                                 " is already running (another process holds " + path + ")");
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
  ~TaskLock() { ::close(fd_); }
  TaskLock(const TaskLock&) = delete;
  TaskLock& operator=(const TaskLock&) = delete;

 private:
  int fd_ = -1;
};

bool TaskLocked(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool held = ::flock(fd, LOCK_SH | LOCK_NB) != 0 && errno == EWOULDBLOCK;
  ::close(fd);
  return held;
}

// What a shard holds, read without changing it.
struct ShardView {
  bool exists = false;
  std::string problem;  // unreadable
  std::int64_t run_id = 0, runs = 0;
  std::string status, error, finished_at;
};

ShardView ReadShard(const std::string& path) {
  ShardView v;
  v.exists = fs::exists(path);
  if (!v.exists) return v;
  try {
    db::Database d(path, db::OpenMode::kReadOnly);
    if (db::StoredSchemaVersion(d) == 0) return v;
    db::Statement st = d.Prepare(
        "SELECT run_id, status, error, finished_at, (SELECT COUNT(*) FROM runs) FROM runs "
        "ORDER BY run_id DESC LIMIT 1");
    if (!st.Step()) return v;
    v.run_id = st.ColumnInt(0);
    v.status = st.ColumnText(1);
    v.error = st.ColumnText(2);
    v.finished_at = st.ColumnText(3);
    v.runs = st.ColumnInt(4);
  } catch (const std::exception& e) {
    v.problem = e.what();
  }
  return v;
}

bool ShardComplete(const std::string& dir, int task) {
  return ReadShard(ShardPath(dir, task)).status == db::status::kComplete;
}

enum class Next { kStart, kDone, kResume };

// What a task does with the shard it finds: nothing (its run is complete), resume the run (it
// failed, or its process died: the task's lock was free), or start afresh (no run, or one that
// died before its first stage committed, which is dropped).
Next ExamineShard(const std::string& path, std::int64_t& run_id, std::ostream& log) {
  if (!fs::exists(path)) return Next::kStart;
  db::ResultsStore store(path);
  const std::vector<db::RunRow> runs = db::ListRuns(store.db());
  if (runs.empty()) return Next::kStart;
  if (runs.size() > 1) {
    throw std::runtime_error(path + " holds " + std::to_string(runs.size()) +
                             " runs; a task's shard holds one");
  }
  const db::RunRow& r = runs.front();
  run_id = r.run_id;
  if (r.status == db::status::kComplete) {
    log << "pcid sweep: run " << r.run_id << " of " << path << " is already complete\n";
    return Next::kDone;
  }
  if (r.status == db::status::kRunning) {
    db::FinishRun(store.db(), r.run_id, false, "stale: its task process is gone");
  }
  if (db::Stages(store.db(), r.run_id).empty()) {
    log << "pcid sweep: run " << r.run_id << " died before its first stage; starting afresh\n";
    store.db().Exec("DELETE FROM runs");
    return Next::kStart;
  }
  return Next::kResume;
}

std::int64_t RunOrResume(const Config& config, std::ostream& log) {
  std::int64_t run_id = 0;
  switch (ExamineShard(config.db, run_id, log)) {
    case Next::kDone:
      return run_id;
    case Next::kResume:
      ResumeRun(config.db, run_id, log);
      return run_id;
    case Next::kStart:
      break;
  }
  return ExecuteRun(config, log);
}

void RemoveDatabase(const std::string& path) {
  std::error_code ec;
  for (const char* suffix : {"", "-wal", "-shm", "-journal"}) fs::remove(path + suffix, ec);
}

// A consistent copy of a database file (VACUUM INTO), renamed into place.
void CopyDatabase(const std::string& from, const std::string& to) {
  const std::string tmp = to + ".copy";
  RemoveDatabase(tmp);
  {
    db::Database src(from, db::OpenMode::kReadOnly);
    db::Statement st = src.Prepare("VACUUM INTO ?");
    st.Bind(1, tmp).Run();
  }
  RemoveDatabase(to);
  fs::rename(tmp, to);
}

// Runs the task in a copy of its shard under `scratch` and copies the shard back when the run
// ends, complete or not.
std::int64_t RunInScratch(Config config, const std::string& scratch, std::ostream& log) {
  const std::string shard = config.db;
  fs::create_directories(scratch);
  const std::string work = (fs::path(scratch) / ("pcid-" + fs::path(shard).stem().string() + "-" +
                                                 std::to_string(::getpid()) + ".sqlite"))
                               .string();
  RemoveDatabase(work);
  if (fs::exists(shard)) CopyDatabase(shard, work);
  config.db = work;
  log << "pcid sweep: writing in " << work << ", copied to " << shard << " at the end\n";
  std::int64_t run_id = 0;
  try {
    run_id = RunOrResume(config, log);
  } catch (...) {
    try {
      CopyDatabase(work, shard);
      RemoveDatabase(work);
    } catch (const std::exception& e) {
      log << "pcid sweep: could not copy " << work << " back: " << e.what() << "\n";
    }
    throw;
  }
  CopyDatabase(work, shard);
  RemoveDatabase(work);
  return run_id;
}

// ---- running tasks locally ------------------------------------------------------------------

pid_t SpawnTask(const std::string& pcid, const std::string& dir, int task, int threads) {
  const std::string log = LocalLog(dir, task);
  std::ofstream(log, std::ios::app)
      << "==== pcid sweep local: task " << task << " at " << db::UtcNow() << "\n";
  std::vector<std::string> args = {
      pcid, "sweep", "task", dir, std::to_string(task), "--threads", std::to_string(threads)};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t files;
  posix_spawn_file_actions_init(&files);
  posix_spawn_file_actions_addopen(&files, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&files, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&files, 1, 2);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);  // signals reach it through us only
  posix_spawnattr_setpgroup(&attr, 0);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, pcid.c_str(), &files, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&files);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) throw std::runtime_error("cannot start " + pcid + ": " + std::strerror(rc));
  return pid;
}

std::string LastLine(const std::string& path) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line)) {
    if (line.find_first_not_of(" \t\r") != std::string::npos) last = line;
  }
  return last;
}

struct Running {
  int task = 0;
  std::chrono::steady_clock::time_point start;
};

void ReportTask(const std::string& dir, const Running& r, int wait_status, std::ostream& log) {
  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - r.start).count();
  char took[32];
  std::snprintf(took, sizeof took, "%.1f s", secs);
  log << "pcid sweep: task " << r.task << ": ";
  if (ShardComplete(dir, r.task)) {
    log << "done in " << took << "\n" << std::flush;
    return;
  }
  if (WIFSIGNALED(wait_status)) {
    log << "killed by signal " << WTERMSIG(wait_status);
  } else {
    log << "failed (exit " << WEXITSTATUS(wait_status) << ")";
  }
  log << " after " << took << ": " << LastLine(LocalLog(dir, r.task)) << "\n" << std::flush;
}

// ---- status ---------------------------------------------------------------------------------

// Task index -> Slurm state code ("PD", "R", ...) of every task still queued, from the jobs
// DIR records (later submissions win). Empty where squeue is missing or fails.
std::map<int, std::string> SlurmQueue(const std::string& dir, std::string& note) {
  std::map<int, std::string> out;
  std::ifstream jobs(fs::path(dir) / "jobs.tsv");
  std::string line;
  while (std::getline(jobs, line)) {
    const std::string job = line.substr(0, line.find('\t'));
    const CommandResult r = RunCommand({"squeue", "-h", "-r", "-j", job, "-o", "%i %t"});
    if (r.exit_code != 0) {
      if (r.output.find("Invalid job id") == std::string::npos) note = "squeue: " + r.output;
      continue;
    }
    std::istringstream in(r.output);
    std::string id, state;
    while (in >> id >> state) {
      const std::size_t underscore = id.find('_');
      if (underscore == std::string::npos) continue;
      try {
        out[std::stoi(id.substr(underscore + 1))] = state + " (job " + id + ")";
      } catch (const std::exception&) {
      }
    }
  }
  return out;
}

TaskStatus StatusOf(const std::string& dir, int task, const std::map<int, std::string>& queue) {
  TaskStatus s;
  s.task = task;
  const Config c = LoadConfigFile(TaskConfigPath(dir, task));
  s.label = c.label;
  s.seed = c.seed;
  const ShardView v = ReadShard(ShardPath(dir, task));
  const auto queued = queue.find(task);
  const bool locked = TaskLocked(LockFile(dir, task));
  if (v.status == db::status::kComplete) {
    s.state = "done";
    s.detail = "run " + std::to_string(v.run_id) + ", finished " + v.finished_at;
  } else if (queued != queue.end()) {
    s.state = queued->second.rfind("PD", 0) == 0 ? "pending" : "running";
    s.detail = "Slurm " + queued->second;
  } else if (locked) {
    s.state = "running";
    s.detail = v.status.empty() ? "starting" : "run " + std::to_string(v.run_id);
  } else if (!v.problem.empty()) {
    s.state = "failed";
    s.detail = "unreadable shard: " + v.problem;
  } else if (v.status == db::status::kRunning) {
    s.state = "failed";
    s.detail = "its process is gone (killed, preempted or lost) while the run was running";
  } else if (v.status == db::status::kFailed) {
    s.state = "failed";
    s.detail = v.error;
  } else {
    s.state = "missing";
    s.detail = v.exists ? "the shard holds no run" : "no shard";
  }
  return s;
}

}  // namespace

std::string TaskConfigPath(const std::string& dir, int task) {
  return TaskFile(dir, "tasks", task, ".toml");
}

std::string ShardPath(const std::string& dir, int task) {
  return TaskFile(dir, "shards", task, ".sqlite");
}

int SweepTaskCount(const std::string& dir) {
  int n = 0;
  while (fs::exists(TaskConfigPath(dir, n))) ++n;
  if (n == 0) {
    throw ConfigError(dir + ": holds no sweep (no tasks/task-0.toml); write one with 'pcid " +
                      "sweep local FILE --out DIR' or 'pcid sweep slurm FILE --out DIR'");
  }
  return n;
}

std::string PrepareSweepDir(const Sweep& sweep, const std::string& dir_in) {
  const std::string dir = Absolute(dir_in);
  const auto task_config = [&](int task) {
    Config c = sweep.runs[static_cast<std::size_t>(task)].config;
    c.db = ShardPath(dir, task);
    c.model_out = ModelFile(dir, task);
    return c;
  };
  if (fs::exists(TaskConfigPath(dir, 0))) {
    const int stored = SweepTaskCount(dir);
    const int n = static_cast<int>(sweep.runs.size());
    for (int i = 0; i < std::max(n, stored); ++i) {
      if (i < n && i < stored && TaskConfig(dir, i) == task_config(i)) {
        continue;
      }
      throw ConfigError(dir + " holds another sweep (" + std::to_string(stored) + " tasks; task " +
                        std::to_string(i) + " differs from run " + std::to_string(i) + " of " +
                        sweep.path + "): give another --out");
    }
    return dir;
  }
  for (const char* sub : {"tasks", "shards", "logs"}) fs::create_directories(fs::path(dir) / sub);
  for (int i = 0; i < static_cast<int>(sweep.runs.size()); ++i) {
    WriteText(TaskConfigPath(dir, i), ToToml(task_config(i)));
  }
  std::ostringstream plan;
  PrintPlan(sweep, plan);
  WriteText((fs::path(dir) / "plan.md").string(), plan.str());
  WriteText((fs::path(dir) / "sweep.toml").string(), sweep.text);
  return dir;
}

SlurmOptions StoredSlurmOptions(const std::string& dir) {
  const std::string path = (fs::path(dir) / "sweep.toml").string();
  if (!fs::exists(path)) return {};
  return ParseSlurmOptions(ReadText(path), path);
}

std::string SbatchScript(const std::string& dir, const SlurmOptions& slurm,
                         const std::string& pcid) {
  const int n = SweepTaskCount(dir);
  if (dir.find_first_of(" \t\n%") != std::string::npos) {
    throw ConfigError(dir + ": a sweep directory for Slurm must have no blanks or '%' in its path");
  }
  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "# Written by 'pcid sweep slurm': one array task per run of the sweep in " << dir << "\n"
    << "# (plan.md). Task i runs run i (tasks/task-<i>.toml) into its own shard,\n"
    << "# shards/task-<i>.sqlite; run again, a task resumes its run or finds it complete.\n"
    << "# Status: pcid sweep status " << dir << "\n"
    << "#SBATCH --job-name=" << slurm.job_name << "\n"
    << "#SBATCH --array=0-" << n - 1
    << (slurm.array_limit > 0 ? "%" + std::to_string(slurm.array_limit) : "") << "\n"
    << "#SBATCH --output=" << dir << "/logs/task-%a.job-%A.out\n"
    << "#SBATCH --cpus-per-task=" << slurm.cpus_per_task << "\n";
  const std::pair<const char*, const std::string*> optional[] = {{"partition", &slurm.partition},
                                                                 {"account", &slurm.account},
                                                                 {"qos", &slurm.qos},
                                                                 {"time", &slurm.time},
                                                                 {"mem", &slurm.mem}};
  for (const auto& [name, value] : optional) {
    if (!value->empty()) s << "#SBATCH --" << name << "=" << *value << "\n";
  }
  s << "#SBATCH " << (slurm.requeue ? "--requeue" : "--no-requeue") << "\n";
  for (const std::string& e : slurm.extra) s << "#SBATCH " << e << "\n";
  s << "exec " << ShellQuote(pcid) << " sweep task " << ShellQuote(dir)
    << " \"$SLURM_ARRAY_TASK_ID\" --threads \"${SLURM_CPUS_PER_TASK:-1}\"";
  if (!slurm.scratch.empty()) s << " --scratch \"" << slurm.scratch << "\"";
  s << "\n";
  return s.str();
}

std::string WriteSbatchScript(const std::string& dir, const SlurmOptions& slurm,
                              const std::string& pcid) {
  const std::string path = (fs::path(dir) / "sweep.sbatch").string();
  WriteText(path, SbatchScript(dir, slurm, pcid));
  fs::permissions(path, fs::perms::owner_exec, fs::perm_options::add);
  return path;
}

std::string SubmitSweep(const std::string& dir, const std::vector<int>& tasks,
                        const SlurmOptions& slurm) {
  const int n = SweepTaskCount(dir);
  std::string spec = tasks.empty() ? "0-" + std::to_string(n - 1) : CompactList(tasks);
  if (slurm.array_limit > 0) spec += "%" + std::to_string(slurm.array_limit);
  const CommandResult r = RunCommand(
      {"sbatch", "--parsable", "--array=" + spec, (fs::path(dir) / "sweep.sbatch").string()});
  if (r.exit_code != 0) {
    throw std::runtime_error("sbatch failed (exit " + std::to_string(r.exit_code) +
                             (r.exit_code == 127 ? ", not found: is this a Slurm node?" : "") +
                             "): " + r.output);
  }
  const std::string job = r.output.substr(0, r.output.find_first_of(";\n"));
  std::ofstream(fs::path(dir) / "jobs.tsv", std::ios::app)
      << job << "\t" << spec << "\t" << db::UtcNow() << "\n";
  return job;
}

std::int64_t RunSweepTask(const std::string& dir_in, int task, const TaskOptions& options,
                          std::ostream& log) {
  const std::string dir = Absolute(dir_in);
  const int n = SweepTaskCount(dir);
  if (task < 0 || task >= n) {
    throw ConfigError(dir + ": no task " + std::to_string(task) + " (the sweep has " +
                      std::to_string(n) + ")");
  }
  Config config = TaskConfig(dir, task);
  if (options.threads > 0) config.num_threads = options.threads;
  const TaskLock lock(LockFile(dir, task), task);
  log << "pcid sweep: task " << task << " of " << dir << " ("
      << (config.label.empty() ? "no label" : config.label) << ", seed " << config.seed << ") on "
      << db::HostName() << "\n";
  if (options.scratch.empty()) return RunOrResume(config, log);
  return RunInScratch(config, options.scratch, log);
}

int RunSweepLocal(const std::string& dir_in, const std::vector<int>& tasks_in, int jobs,
                  const std::string& pcid, std::ostream& log) {
  const std::string dir = Absolute(dir_in);
  std::vector<int> tasks = tasks_in, todo;
  if (tasks.empty()) {
    for (int i = 0; i < SweepTaskCount(dir); ++i) tasks.push_back(i);
  }
  for (int t : tasks) {
    if (ShardComplete(dir, t)) {
      log << "pcid sweep: task " << t << ": already done\n";
    } else {
      todo.push_back(t);
    }
  }
  jobs = std::max(1, jobs);
  const int threads = std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / jobs);
  log << "pcid sweep: " << todo.size() << " task(s) to run in " << dir << ", " << jobs
      << " at a time (logs: " << dir << "/logs/local-task-<i>.out)\n"
      << std::flush;
  std::map<pid_t, Running> running;
  std::size_t next = 0;
  bool forwarded = false;
  while (next < todo.size() || !running.empty()) {
    while (!Interrupted() && static_cast<int>(running.size()) < jobs && next < todo.size()) {
      const int t = todo[next++];
      running[SpawnTask(pcid, dir, t, threads)] = {t, std::chrono::steady_clock::now()};
    }
    if (running.empty()) break;
    if (Interrupted() && !forwarded) {
      for (const auto& [pid, r] : running) ::kill(pid, SIGTERM);  // each marks its run failed
      forwarded = true;
    }
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, 0);
    if (pid < 0 && errno == EINTR) continue;
    if (pid < 0) throw std::runtime_error(std::string("waitpid: ") + std::strerror(errno));
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    ReportTask(dir, it->second, status, log);
    running.erase(it);
  }
  int not_done = 0;
  for (int t : tasks) not_done += ShardComplete(dir, t) ? 0 : 1;
  return not_done;
}

std::vector<TaskStatus> SweepStatus(const std::string& dir_in) {
  const std::string dir = Absolute(dir_in);
  const int n = SweepTaskCount(dir);
  std::string note;  // why squeue did not answer, if it did not; the shards still tell
  const std::map<int, std::string> queue = SlurmQueue(dir, note);
  std::vector<TaskStatus> out;
  for (int i = 0; i < n; ++i) out.push_back(StatusOf(dir, i, queue));
  return out;
}

void PrintSweepStatus(const std::string& dir_in, const std::vector<TaskStatus>& status,
                      std::ostream& out) {
  const std::string dir = Absolute(dir_in);
  std::map<std::string, std::vector<int>> by_state;
  for (const TaskStatus& s : status) by_state[s.state].push_back(s.task);
  out << "sweep " << dir << ": " << status.size() << " tasks:";
  const char* states[] = {"done", "failed", "running", "pending", "missing"};
  for (const char* st : states) {
    out << " " << by_state[st].size() << " " << st << (std::string(st) == "missing" ? "" : ",");
  }
  out << "\n\n| task | state | label | seed | detail |\n|---:|---|---|---:|---|\n";
  for (const TaskStatus& s : status) {
    out << "| " << s.task << " | " << s.state << " | " << (s.label.empty() ? "-" : s.label) << " | "
        << s.seed << " | " << s.detail << " |\n";
  }
  std::vector<int> redo = by_state["failed"];
  redo.insert(redo.end(), by_state["missing"].begin(), by_state["missing"].end());
  std::sort(redo.begin(), redo.end());
  if (!redo.empty()) {
    const std::string list = CompactList(redo);
    out << "\nrun the failed and missing tasks again: pcid sweep slurm --out " << dir << " --only "
        << list << " --submit\n  (or on this machine: pcid sweep local --out " << dir << " --only "
        << list << ")\n";
  }
  if (!by_state["done"].empty()) {
    out << "\nmerge the done tasks: pcid merge merged.sqlite " << dir << "\n";
  }
}

std::vector<std::string> SweepShards(const std::string& dir) {
  std::vector<std::string> out;
  const int n = SweepTaskCount(dir);
  for (int i = 0; i < n; ++i) {
    if (fs::exists(ShardPath(dir, i))) out.push_back(ShardPath(dir, i));
  }
  return out;
}

}  // namespace pcid::eval
