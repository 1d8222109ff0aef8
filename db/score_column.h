// A table-valued function over a caller's arrays of (window id, value), so that one
// INSERT ... SELECT stores a whole channel of scores:
//
//   INSERT INTO score_values(run_id, channel_no, window_id, value)
//     SELECT ?1, ?2, window_id, value FROM pcid_score_column(?3)
//
// with ?3 bound by BindScoreColumn. One statement keeps its B-tree cursor between rows, so rows
// in key order are appended without a search from the root, and the per-row cost of binding,
// stepping and resetting a statement (and of the connection's mutex) is paid once.
//
// The function reads the arrays only while the statement runs; it copies nothing. It is not a
// table users can query: without the bound pointer it refuses to plan.
#pragma once

#include <sqlite3.h>

#include <cstddef>
#include <cstdint>

namespace pcid::db {

struct ScoreColumn {
  const std::int64_t* window_ids = nullptr;
  const double* values = nullptr;
  std::size_t size = 0;
};

// Makes pcid_score_column known to the connection (once per connection).
void RegisterScoreColumn(sqlite3* db);

// Binds `column` (which must outlive the statement's run) as parameter `index` of `stmt`.
void BindScoreColumn(sqlite3_stmt* stmt, int index, const ScoreColumn* column);

}  // namespace pcid::db
