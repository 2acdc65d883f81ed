# Test support: a process launcher, temp dirs, waits on conditions, the coordinator run on a scene
# and a function run in a child process (test_support.hpp); the reader of results.h5
# (results_reader.hpp: the outputs read back from real files); fault_node, a second, independent
# implementation of the node protocol that can misbehave on purpose; test geometry
# (die_filling.hpp, rigid_transform.hpp, sampled_sdf.hpp); and independent references
# (drag_reference.hpp, sdf_reference.hpp).
add_library(test_support STATIC test_support.cpp results_reader.cpp)
target_link_libraries(test_support PUBLIC granair_core granair_io GTest::gtest
                      nlohmann_json::nlohmann_json PRIVATE granair_warnings)
target_compile_definitions(test_support PUBLIC
  GRANAIR_SOURCE_DIR="${GRANAIR_ROOT}"
  GRANAIR_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")

add_executable(fault_node fault_node.cpp)
target_link_libraries(fault_node PRIVATE granair_messaging CLI11::CLI11 Threads::Threads
                      granair_warnings)

# Test geometry: the die-filling walls (a table with a die and a sliding shoe, for the DEM
# validation; the product builds its walls from the scene), and the rigid transforms and the sampled
# SDF, geometry nodes no product code uses yet; with their unit tests.
add_library(test_geometry STATIC die_filling.cpp rigid_transform.cpp sampled_sdf.cpp)
target_link_libraries(test_geometry PUBLIC granair_geometry PRIVATE granair_warnings)
add_executable(support_unit_tests die_filling_test.cpp rigid_transform_test.cpp
                                  sampled_sdf_test.cpp)
target_link_libraries(support_unit_tests PRIVATE test_geometry GTest::gtest_main granair_warnings)
gtest_discover_tests(support_unit_tests PROPERTIES LABELS unit TIMEOUT 60)

# dem-node with slow outputs (slow_output_node.cpp), for the heartbeats' busy flag.
add_executable(slow_output_node slow_output_node.cpp)
target_link_libraries(slow_output_node PRIVATE dem_adapter granair_warnings)
