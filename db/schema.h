// The results database's schema: its version, creation and upgrade, and the helpers its DDL
// uses. The names stored in it (roles, splits, statuses, methods, subsets, metrics, parameters)
// are defined once, in db/vocabulary.h.
#pragma once

#include <array>
#include <string>
#include <string_view>

#include "db/vocabulary.h"

namespace pcid::db {

// Bumped whenever a table or column changes meaning; stored in schema_info. Version 2 added
// runs.host / pid / heartbeat_at, and the channels, stages and fitted_models tables; version 3 the
// replays and replay_deviations tables; version 4 the provenance of imported channels
// (channels.direction, source_file, source_sha256, imported_at); version 5 the closed-loop
// protocol (the role and split 'closed_loop', the closed_loop_episodes and closed_loop_proposals
// tables, the closed_loop_scores view); version 6 the score layout (the scores table became
// score_channels and score_values, keyed by run, channel number and window, and the view scores).
// An older file is upgraded in place when opened.
inline constexpr int kSchemaVersion = 7;

// Creates the schema in an empty database, or upgrades an older one in place (in one
// transaction). Throws DbError for a file written by a newer pcid.
class Database;
void CreateOrUpgradeSchema(Database& db);
// The schema version a file records, without upgrading it: 0 for a file with no pcid schema.
// Throws DbError for an unreadable version.
int StoredSchemaVersion(Database& db);

// A random RFC 4122 version-4 UUID, e.g. "0b7c...-4...-a...-...".
std::string NewUuid();

// ' a ', ' b ' as SQL text for a CHECK (x IN (...)) clause.
template <std::size_t N>
std::string SqlList(const std::array<std::string_view, N>& names) {
  std::string out;
  for (std::size_t i = 0; i < N; ++i) {
    if (i) out.append(", ");
    out.push_back('\'');
    out.append(names[i]);
    out.push_back('\'');
  }
  return out;
}

}  // namespace pcid::db
