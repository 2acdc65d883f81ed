# System tests: whole runs of the shipped scenes, outputs read back from real files.
add_executable(system_tests system_test.cpp coupled_system_test.cpp die_filling_system_test.cpp)
target_link_libraries(system_tests PRIVATE test_support granair_io nlohmann_json::nlohmann_json
                      GTest::gtest_main granair_warnings)
add_dependencies(system_tests coordinator dem-node cfd-node)
if(GRANAIR_SANITIZE)
  # Long runs are shortened under the sanitizers (about 25x slower).
  target_compile_definitions(system_tests PRIVATE GRANAIR_SANITIZED=1)
endif()
gtest_discover_tests(system_tests PROPERTIES LABELS system TIMEOUT 300 DISCOVERY_TIMEOUT 30)

# Probes end to end: free fall with the real dem-node, a failing run with fault_node.
add_executable(probe_system_tests probe_system_test.cpp)
target_link_libraries(probe_system_tests PRIVATE test_support granair_io
                      nlohmann_json::nlohmann_json GTest::gtest_main granair_warnings)
add_dependencies(probe_system_tests coordinator dem-node fault_node)
gtest_discover_tests(probe_system_tests PROPERTIES LABELS system TIMEOUT 300 DISCOVERY_TIMEOUT 30)
