# Protocol integration tests: real processes (coordinator, dem-node, cfd-node, fault_node)
# over real ZeroMQ sockets, each test in its own temp dir with its own ipc endpoint.
add_executable(protocol_tests protocol_test.cpp)
target_link_libraries(protocol_tests PRIVATE test_support granair_io nlohmann_json::nlohmann_json
                      GTest::gtest_main granair_warnings)
add_dependencies(protocol_tests coordinator dem-node cfd-node fault_node)
gtest_discover_tests(protocol_tests PROPERTIES LABELS protocol TIMEOUT 120
                     DISCOVERY_TIMEOUT 30)

# The coordinator's socket against strangers, and lost or repeated messages (wire_test.cpp):
# the strangers are cppzmq sockets of the test itself.
add_executable(wire_tests wire_test.cpp)
target_link_libraries(wire_tests PRIVATE test_support granair_messaging cppzmq
                      nlohmann_json::nlohmann_json GTest::gtest_main granair_warnings)
add_dependencies(wire_tests coordinator dem-node fault_node slow_output_node)
gtest_discover_tests(wire_tests PROPERTIES LABELS protocol TIMEOUT 60 DISCOVERY_TIMEOUT 30)
