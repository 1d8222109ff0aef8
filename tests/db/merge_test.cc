// Merges that need no runs: shards of another schema version, files that are not results
// databases and absent shards are refused, and the output is left as it was. Merges of the shards
// a sweep writes: tests/e2e/sweep_test.cc.
#include "db/merge.h"

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "db/database.h"
#include "db/schema.h"
#include "tests/common/test_util.h"

namespace pcid {
namespace {

std::string Bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// An empty results database of this schema version, its schema_version then set to `version`.
std::string EmptyDatabase(const std::string& path, const std::string& version = "") {
  db::Database d(path);
  db::CreateOrUpgradeSchema(d);
  if (!version.empty()) {
    d.Prepare("UPDATE schema_info SET value = ? WHERE key = 'schema_version'")
        .Bind(1, version)
        .Run();
  }
  return path;
}

std::string MergeError(const std::string& out, const std::vector<std::string>& shards) {
  try {
    db::MergeShards(out, shards);
  } catch (const db::DbError& e) {
    return e.what();
  }
  return "";
}

TEST(Merge, ShardsOfAnotherSchemaVersionAreRefusedAndTheOutputIsLeftAsItWas) {
  const std::string dir = testing::MakeTempDir("pcid-merge-version");
  const std::string out = EmptyDatabase(dir + "/out.sqlite");
  const std::string before = Bytes(out);
  const std::string newer = EmptyDatabase(dir + "/v9.sqlite", "9");
  const std::string older = EmptyDatabase(dir + "/v1.sqlite", "1");
  const std::string fine = EmptyDatabase(dir + "/v2.sqlite");
  std::string e = MergeError(out, {fine, newer});
  EXPECT_NE(e.find("shard '" + newer + "': schema version 9, this pcid merges version " +
                   std::to_string(db::kSchemaVersion) + " (written by a newer pcid)"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("'" + out + "' is unchanged"), std::string::npos) << e;
  e = MergeError(out, {older});
  EXPECT_NE(e.find("schema version 1"), std::string::npos) << e;
  EXPECT_NE(e.find("pcid runs --db " + older), std::string::npos) << e;  // how to upgrade it
  testing::WriteText(dir + "/plain.sqlite", "");
  {
    db::Database plain(dir + "/plain.sqlite");
    plain.Exec("CREATE TABLE t(x)");
  }
  e = MergeError(out, {dir + "/plain.sqlite"});
  EXPECT_NE(e.find("not a pcid results database"), std::string::npos) << e;
  e = MergeError(out, {dir + "/absent.sqlite"});
  EXPECT_NE(e.find("shard '" + dir + "/absent.sqlite': no such file"), std::string::npos) << e;
  EXPECT_EQ(Bytes(out), before);
  // An output that is someone else's database is not turned into a results database.
  const std::string plain_before = Bytes(dir + "/plain.sqlite");
  e = MergeError(dir + "/plain.sqlite", {fine});
  EXPECT_NE(e.find("is not a pcid results database"), std::string::npos) << e;
  EXPECT_EQ(Bytes(dir + "/plain.sqlite"), plain_before);
  EXPECT_EQ(MergeError(out, {fine}), "");  // an empty shard merges nothing
}

}  // namespace
}  // namespace pcid
