// Merging results databases: the runs of several files written by separate processes (the
// per-task shards of a sweep, databases from several machines) copied into one, so that every
// query, `pcid compare` and the replication report read the merged file as if one process had
// written it.
//
// Columns are read from the files, not from a list: every column OUT and the shard share is
// copied, a column only OUT has takes its default, and a column only the shard has (a pcid that
// added one within the same schema version) is added to OUT first, so no value is dropped.
//
// Every run gets a new run_id in OUT, in the order the shards are given (and by run id within a
// shard); every row that hangs off it is copied with it -- found from the schema, not from a
// list: every table with a run_id column, and every table whose rows reference a window
// (scores). Two id spaces are renumbered: run_id, and window_id (windows, and every column that
// references windows(window_id): windows.base_window_id, scores, rollouts), shifted per run past
// OUT's largest window id, so the order of a run's windows and every reference between them are
// kept. A run is identified by runs.uuid: a run whose UUID OUT already holds is not copied again
// (merging the same shard twice adds nothing), except that a complete run replaces an incomplete
// copy of itself. Runs that are not complete are skipped unless include_incomplete.
//
// Shards are opened read only and checked first (a readable SQLite file, SQLite's quick_check,
// the same schema version as this pcid); then the whole merge is one transaction on OUT, so on
// any failure OUT is left as it was (and a file that did not exist before is removed again).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace pcid::db {

struct MergeOptions {
  bool include_incomplete = false;  // also copy runs that are 'running' or 'failed'
};

// One run of a shard and what became of it.
struct MergeEntry {
  std::string shard;
  std::int64_t shard_run_id = 0;
  std::string uuid, label, status;
  std::int64_t seed = 0;
  std::int64_t run_id = 0;  // its id in OUT (0 when skipped)
  bool replaced = false;    // it replaced an incomplete copy of itself
  std::string reason;       // why it was skipped
};

struct MergeResult {
  std::vector<MergeEntry> merged;
  std::vector<MergeEntry> skipped;           // incomplete, or already in OUT
  std::map<std::string, std::int64_t> rows;  // rows copied, by table
  // "table.column (from SHARD)" of every column a shard had and OUT lacked, added to OUT.
  std::vector<std::string> added_columns;
  std::int64_t TotalRows() const;
};

// Copies the runs of `shards` into the database `out` (created if missing; an older schema is
// upgraded first; an existing file that is not a pcid database is refused). Throws DbError
// naming the shard and the problem: a missing, unreadable or corrupt file, another schema
// version, `out` itself given as a shard, or any failure while copying -- OUT is then unchanged.
MergeResult MergeShards(const std::string& out, const std::vector<std::string>& shards,
                        const MergeOptions& options = {});

}  // namespace pcid::db
