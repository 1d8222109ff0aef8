# Physics: PushT on Chipmunk2D (Debian: libchipmunk-dev, which ships no CMake or pkg-config
# file) with Boost.Geometry for the coverage areas. Nothing else of pcid.
find_path(CHIPMUNK_INCLUDE_DIR chipmunk/chipmunk.h REQUIRED)
find_library(CHIPMUNK_LIBRARY chipmunk REQUIRED)

add_library(pcid_physics coverage.cc pusht.cc replay.cc)
target_include_directories(pcid_physics PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(pcid_physics SYSTEM PRIVATE ${CHIPMUNK_INCLUDE_DIR})
target_link_libraries(pcid_physics PUBLIC Eigen3::Eigen PRIVATE ${CHIPMUNK_LIBRARY} Boost::boost
                                   pcid_warnings)
