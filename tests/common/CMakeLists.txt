# Helpers every test directory may link; none links a pcid library.
#   pcid_test_util        temporary folders, text files, the real data's folder, a small run
#                         config (test_util.h): the standard library only
#   pcid_test_zarr        zarr v2 arrays and replay buffers (zarr_writer.h): libblosc
#   pcid_test_paper_refs  the paper's numbering and the citation checker (paper_refs.h)
add_library(pcid_test_util STATIC test_util.cc)
target_include_directories(pcid_test_util PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(pcid_test_util PRIVATE PCID_TEST_DATA_DIR="${PCID_TEST_DATA_DIR}")
target_link_libraries(pcid_test_util PRIVATE pcid_warnings)

add_library(pcid_test_zarr STATIC zarr_writer.cc)
target_link_libraries(pcid_test_zarr PUBLIC pcid_test_util PRIVATE PkgConfig::BLOSC pcid_warnings)

add_library(pcid_test_paper_refs STATIC paper_refs.cc)
target_include_directories(pcid_test_paper_refs PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pcid_test_paper_refs PRIVATE pcid_warnings)
