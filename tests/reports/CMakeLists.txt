# Reports: the report formats and `compare` over runs made in this process. Links pcid_reports
# and, to make the runs it reads, pcid_runner (below it in the test order).
pcid_test(reports_test SOURCES reports_test.cc LIBS pcid_reports pcid_runner pcid_test_util
                                                    pcid_test_paper_refs)
