add_library(granair_core STATIC check.cpp log.cpp)
target_include_directories(granair_core PUBLIC ${GRANAIR_ROOT})
target_link_libraries(granair_core PUBLIC Eigen3::Eigen PRIVATE granair_warnings)
