#include "db/score_column.h"

#include <new>

#include "db/database.h"

namespace pcid::db {
namespace {

constexpr const char* kPointerType = "pcid_score_column";
constexpr int kSourceColumn = 2;  // the hidden column the bound arrays arrive in

struct Cursor {
  sqlite3_vtab_cursor base;  // first, as SQLite requires
  const ScoreColumn* column = nullptr;
  std::size_t row = 0;
};

Cursor* AsCursor(sqlite3_vtab_cursor* c) { return reinterpret_cast<Cursor*>(c); }

int Connect(sqlite3* db, void*, int, const char* const*, sqlite3_vtab** out, char**) {
  const int rc =
      sqlite3_declare_vtab(db, "CREATE TABLE x(window_id INTEGER, value REAL, source HIDDEN)");
  if (rc != SQLITE_OK) return rc;
  auto* table = static_cast<sqlite3_vtab*>(sqlite3_malloc(sizeof(sqlite3_vtab)));
  if (!table) return SQLITE_NOMEM;
  *table = sqlite3_vtab{};
  *out = table;
  return SQLITE_OK;
}

int Disconnect(sqlite3_vtab* table) {
  sqlite3_free(table);
  return SQLITE_OK;
}

// Plannable only with source = ?, which is passed to Filter and not checked again.
int BestIndex(sqlite3_vtab*, sqlite3_index_info* info) {
  for (int i = 0; i < info->nConstraint; ++i) {
    const auto& c = info->aConstraint[i];
    if (c.iColumn != kSourceColumn || c.op != SQLITE_INDEX_CONSTRAINT_EQ) continue;
    if (!c.usable) return SQLITE_CONSTRAINT;
    info->aConstraintUsage[i].argvIndex = 1;
    info->aConstraintUsage[i].omit = 1;
    info->estimatedCost = 1.0;
    info->idxNum = 1;
    return SQLITE_OK;
  }
  return SQLITE_CONSTRAINT;
}

int Open(sqlite3_vtab*, sqlite3_vtab_cursor** out) {
  auto* c = new (std::nothrow) Cursor{};
  if (!c) return SQLITE_NOMEM;
  *out = &c->base;
  return SQLITE_OK;
}

int Close(sqlite3_vtab_cursor* c) {
  delete AsCursor(c);
  return SQLITE_OK;
}

int Filter(sqlite3_vtab_cursor* cursor, int, const char*, int argc, sqlite3_value** argv) {
  Cursor* c = AsCursor(cursor);
  c->column = argc == 1
                  ? static_cast<const ScoreColumn*>(sqlite3_value_pointer(argv[0], kPointerType))
                  : nullptr;
  c->row = 0;
  return SQLITE_OK;
}

int Next(sqlite3_vtab_cursor* c) {
  ++AsCursor(c)->row;
  return SQLITE_OK;
}

int Eof(sqlite3_vtab_cursor* cursor) {
  const Cursor* c = AsCursor(cursor);
  return !c->column || c->row >= c->column->size;
}

int Column(sqlite3_vtab_cursor* cursor, sqlite3_context* ctx, int i) {
  const Cursor* c = AsCursor(cursor);
  if (i == 0) {
    sqlite3_result_int64(ctx, c->column->window_ids[c->row]);
  } else if (i == 1) {
    sqlite3_result_double(ctx, c->column->values[c->row]);
  } else {
    sqlite3_result_null(ctx);
  }
  return SQLITE_OK;
}

int Rowid(sqlite3_vtab_cursor* c, sqlite3_int64* rowid) {
  *rowid = static_cast<sqlite3_int64>(AsCursor(c)->row);
  return SQLITE_OK;
}

// Eponymous only (no xCreate): it exists in every schema of the connection, under its name.
sqlite3_module MakeModule() {
  sqlite3_module m{};
  m.xConnect = Connect;
  m.xBestIndex = BestIndex;
  m.xDisconnect = Disconnect;
  m.xOpen = Open;
  m.xClose = Close;
  m.xFilter = Filter;
  m.xNext = Next;
  m.xEof = Eof;
  m.xColumn = Column;
  m.xRowid = Rowid;
  return m;
}

}  // namespace

void RegisterScoreColumn(sqlite3* db) {
  static const sqlite3_module kModule = MakeModule();
  if (sqlite3_create_module_v2(db, kPointerType, &kModule, nullptr, nullptr) != SQLITE_OK) {
    throw DbError(std::string("registering pcid_score_column: ") + sqlite3_errmsg(db));
  }
}

void BindScoreColumn(sqlite3_stmt* stmt, int index, const ScoreColumn* column) {
  if (sqlite3_bind_pointer(stmt, index, const_cast<ScoreColumn*>(column), kPointerType, nullptr) !=
      SQLITE_OK) {
    throw DbError(std::string("binding a score column: ") +
                  sqlite3_errmsg(sqlite3_db_handle(stmt)));
  }
}

}  // namespace pcid::db
