# The results database: schema upgrades and refusals, and merges that need no runs (merges of the
# shards a sweep writes need runs: tests/e2e/sweep_test.cc). Links pcid_db (and pcid_stats).
pcid_test(schema_test SOURCES schema_test.cc LIBS pcid_db pcid_test_util)
pcid_test(merge_test SOURCES merge_test.cc LIBS pcid_db pcid_test_util)
