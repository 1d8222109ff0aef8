// Every stored row of a small PushT-default run stays bit-identical: the run of
// tests/fixtures/regression.toml is compared, table by table, with the rows stored in
// tests/fixtures/regression_rows.txt. A deliberate change of rows regenerates the file with
// PCID_UPDATE_FIXTURES=1 (and says why in its commit).
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "db/database.h"
#include "db/dump.h"
#include "tests/test_util.h"

namespace pcid {
namespace {

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(Regression, PushTDefaultRowsMatchTheStoredFixture) {
  const std::string dir = testing::MakeTempDir("pcid-regression");
  const std::string db_path = dir + "/r.sqlite";
  const std::string fixture = std::string(PCID_SOURCE_DIR) + "/tests/fixtures/regression_rows.txt";
  const std::string cmd = std::string(PCID_BINARY) + " run --config " + PCID_SOURCE_DIR +
                          "/tests/fixtures/regression.toml --db " + db_path + " > " + dir +
                          "/log 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << ReadAll(dir + "/log");
  db::Database db(db_path);
  const std::string dump = db::DumpRun(db, 1);
  const char* update = std::getenv("PCID_UPDATE_FIXTURES");
  if (update && std::string(update) == "1") {
    testing::WriteText(fixture, dump);
    GTEST_SKIP() << "fixture rewritten: " << fixture;
  }
  const std::string stored = ReadAll(fixture);
  ASSERT_FALSE(stored.empty()) << fixture << " is missing";
  const auto now = db::SplitDump(dump);
  std::map<std::string, std::string> now_by_table(now.begin(), now.end());
  for (const auto& [table, rows] : db::SplitDump(stored)) {
    ASSERT_TRUE(now_by_table.count(table)) << "table " << table << " no longer dumped";
    const std::string& got = now_by_table[table];
    if (got == rows) continue;
    // Name the first differing row rather than printing two large blobs.
    std::istringstream a(rows), b(got);
    std::string la, lb;
    int line = 0;
    while (true) {
      const bool ha = static_cast<bool>(std::getline(a, la));
      const bool hb = static_cast<bool>(std::getline(b, lb));
      ++line;
      if (!ha && !hb) break;
      if (!ha || !hb || la != lb) {
        ADD_FAILURE() << "table " << table << ", row " << line
                      << ":\n  stored: " << (ha ? la : "<none>")
                      << "\n  now:    " << (hb ? lb : "<none>");
        break;
      }
    }
  }
}

}  // namespace
}  // namespace pcid
