# The conformance suite (node-conformance, docs/writing-a-node.md "Check your node"): plays the
# coordinator against any node program and checks the protocol's rules, one line per check.
add_executable(node-conformance node_conformance.cpp checks.cpp harness.cpp scenes.cpp)
target_link_libraries(node-conformance PRIVATE coordinator_lib test_support CLI11::CLI11
                      Threads::Threads granair_warnings)

# granair_add_conformance(NAME ROLE COMMAND...): the CTest Conformance.NAME (label conformance)
# runs node-conformance --role ROLE against COMMAND (a program and its arguments; generator
# expressions such as $<TARGET_FILE:dem-node> work). Callable from any CMakeLists processed
# after tests/.
function(granair_add_conformance name role)
  if(NOT role MATCHES "^(dem|cfd)$")
    message(FATAL_ERROR "granair_add_conformance(${name}): ROLE must be dem or cfd, not '${role}'")
  endif()
  if(ARGC LESS 3)
    message(FATAL_ERROR "granair_add_conformance(${name}): no node COMMAND")
  endif()
  # Under the sanitizers every node is 10-25x slower: a longer wait per answer.
  if(GRANAIR_SANITIZE)
    set(wait 30)
  else()
    set(wait 10)
  endif()
  add_test(NAME Conformance.${name}
           COMMAND $<TARGET_FILE:node-conformance> --role ${role} --timeout ${wait} -- ${ARGN})
  set_tests_properties(Conformance.${name} PROPERTIES LABELS conformance TIMEOUT 300)
endfunction()

granair_add_conformance(dem-node dem $<TARGET_FILE:dem-node>)
granair_add_conformance(cfd-node cfd $<TARGET_FILE:cfd-node>)

# The suite itself against fault_node: rules kept pass, each rule broken fails its check.
add_executable(conformance_tests conformance_test.cpp)
target_link_libraries(conformance_tests PRIVATE test_support GTest::gtest_main granair_warnings)
add_dependencies(conformance_tests node-conformance fault_node)
gtest_discover_tests(conformance_tests PROPERTIES LABELS protocol TIMEOUT 120
                     DISCOVERY_TIMEOUT 30)
