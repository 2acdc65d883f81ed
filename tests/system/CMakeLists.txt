# System tests: whole runs of the shipped scenes, outputs read back from real files.
add_executable(system_tests system_test.cpp coupled_system_test.cpp split_scene_system_test.cpp
               dashpot_system_test.cpp periodic_system_test.cpp models_system_test.cpp)
target_link_libraries(system_tests PRIVATE test_support granair_io GTest::gtest_main
                      granair_warnings)
add_dependencies(system_tests coordinator dem-node cfd-node)
# configs/pour_box.yaml: the whole pour, or its first 0.05 s (GRANAIR_SYSTEM_WHOLE_POUR).
if(GRANAIR_SYSTEM_WHOLE_POUR)
  set(pour_left_out PourBoxScene.FirstFiftyMillisecondsOfThePourKeepEveryBeadInTheBox)
else()
  set(pour_left_out PourBoxScene.PourComesToRestInsideTheBoxAsARandomPacking)
endif()
gtest_discover_tests(system_tests TEST_FILTER "-${pour_left_out}"
                     PROPERTIES LABELS system TIMEOUT 300 DISCOVERY_TIMEOUT 30)

# The die-filling scenes, shortened (GRANAIR_SYSTEM_DIE_FILLING).
if(GRANAIR_SYSTEM_DIE_FILLING)
  add_executable(die_filling_system_tests die_filling_system_test.cpp)
  target_link_libraries(die_filling_system_tests PRIVATE test_support granair_io
                        GTest::gtest_main granair_warnings)
  add_dependencies(die_filling_system_tests coordinator dem-node cfd-node)
  gtest_discover_tests(die_filling_system_tests PROPERTIES LABELS system TIMEOUT 300
                       DISCOVERY_TIMEOUT 30)
endif()

# Probes end to end: free fall with the real dem-node, a failing run with fault_node.
add_executable(probe_system_tests probe_system_test.cpp)
target_link_libraries(probe_system_tests PRIVATE test_support granair_io GTest::gtest_main
                      granair_warnings)
add_dependencies(probe_system_tests coordinator dem-node fault_node)
gtest_discover_tests(probe_system_tests PROPERTIES LABELS system TIMEOUT 300 DISCOVERY_TIMEOUT 30)

# The settle's walls at rest, with each DEM node that is built (~10 s).
add_executable(settle_walls_system_tests settle_walls_system_test.cpp)
target_link_libraries(settle_walls_system_tests PRIVATE test_support granair_io GTest::gtest_main
                      granair_warnings)
add_dependencies(settle_walls_system_tests coordinator dem-node)
if(GRANAIR_PYTHON_NODE)
  target_compile_definitions(settle_walls_system_tests PRIVATE GRANAIR_TEST_PYTHON_NODE)
  add_dependencies(settle_walls_system_tests python-dem-node)
endif()
if(GRANAIR_HAVE_LIGGGHTS)
  target_compile_definitions(settle_walls_system_tests PRIVATE GRANAIR_TEST_LIGGGHTS_NODE)
  add_dependencies(settle_walls_system_tests liggghts-node)
endif()
gtest_discover_tests(settle_walls_system_tests PROPERTIES LABELS system TIMEOUT 300
                     DISCOVERY_TIMEOUT 30)

# The gas cell size rule through the coordinator: a warned run's log and summary, a refusal.
add_executable(gas_cell_size_system_tests gas_cell_size_system_test.cpp)
target_link_libraries(gas_cell_size_system_tests PRIVATE test_support GTest::gtest_main
                      granair_warnings)
add_dependencies(gas_cell_size_system_tests coordinator dem-node cfd-node)
gtest_discover_tests(gas_cell_size_system_tests PROPERTIES LABELS system TIMEOUT 300
                     DISCOVERY_TIMEOUT 30)

# Output that is never destroyed and bounded, validated input: the --out lock, write errors,
# a killed coordinator's leftovers, bad paths, oversized scenes, bad arrays, lost particles.
add_executable(robustness_system_tests robustness_system_test.cpp)
target_link_libraries(robustness_system_tests PRIVATE test_support granair_io GTest::gmock
                      GTest::gtest_main granair_warnings)
add_dependencies(robustness_system_tests coordinator dem-node fault_node)
gtest_discover_tests(robustness_system_tests PROPERTIES LABELS system TIMEOUT 300
                     DISCOVERY_TIMEOUT 30)

# Checkpoints and --restart, bit for bit, with the real nodes; a packing read back with its radii.
add_executable(checkpoint_system_tests checkpoint_test.cpp)
target_link_libraries(checkpoint_system_tests PRIVATE test_support granair_io GTest::gtest_main
                      granair_warnings)
add_dependencies(checkpoint_system_tests coordinator dem-node cfd-node)
gtest_discover_tests(checkpoint_system_tests PROPERTIES LABELS system TIMEOUT 300
                     DISCOVERY_TIMEOUT 30)

# python-dem-node through the coordinator (GRANAIR_PYTHON_NODE: python-node/CMakeLists.txt found
# Debian's python3-zmq, python3-protobuf and python3-numpy): the settling sphere with cfd-node
# (label validation), free fall, resting on a plane and its failures (label system). ~25 s.
if(GRANAIR_PYTHON_NODE)
  add_executable(python_node_tests python_node_test.cpp)
  target_link_libraries(python_node_tests PRIVATE test_support granair_io GTest::gtest_main
                        granair_warnings)
  add_dependencies(python_node_tests coordinator cfd-node python-dem-node)
  gtest_discover_tests(python_node_tests TEST_FILTER "*PythonNodeSettling*"
                       PROPERTIES LABELS validation TIMEOUT 300 DISCOVERY_TIMEOUT 30)
  gtest_discover_tests(python_node_tests TEST_FILTER "-*PythonNodeSettling*"
                       PROPERTIES LABELS system TIMEOUT 300 DISCOVERY_TIMEOUT 30)
endif()

# A DEM node under mpirun (nodes.dem.mpi_ranks): the spawn secret, rank 0's pid and segments, the
# whole tree ended; the scene's node programs. Skipped where no mpirun is on PATH.
add_executable(mpi_launch_system_tests mpi_launch_system_test.cpp)
target_link_libraries(mpi_launch_system_tests PRIVATE test_support granair_io GTest::gmock
                      GTest::gtest_main granair_warnings)
add_dependencies(mpi_launch_system_tests coordinator dem-node)
gtest_discover_tests(mpi_launch_system_tests PROPERTIES LABELS system TIMEOUT 300
                     DISCOVERY_TIMEOUT 30)

# liggghts-node end to end, alone and under mpirun -np 2 (when LIGGGHTS is built).
if(GRANAIR_HAVE_LIGGGHTS)
  add_executable(liggghts_system_tests liggghts_system_test.cpp)
  target_link_libraries(liggghts_system_tests PRIVATE test_support granair_io GTest::gtest_main
                        granair_warnings)
  target_compile_definitions(liggghts_system_tests PRIVATE GRANAIR_MPIEXEC="${MPIEXEC_EXECUTABLE}")
  add_dependencies(liggghts_system_tests coordinator dem-node liggghts-node)
  gtest_discover_tests(liggghts_system_tests PROPERTIES LABELS system TIMEOUT 300
                       DISCOVERY_TIMEOUT 30)
endif()

# What a scene says about particles and walls: initial velocities, bodies,
# CSG walls, inlet ramps, with the real nodes; the DEM nodes that lack a model refused by name.
add_executable(scene_keys_system_tests scene_keys_system_test.cpp)
target_link_libraries(scene_keys_system_tests PRIVATE test_support granair_io GTest::gtest_main
                      granair_warnings)
add_dependencies(scene_keys_system_tests coordinator dem-node cfd-node)
if(GRANAIR_HAVE_LIGGGHTS)
  add_dependencies(scene_keys_system_tests liggghts-node)
  target_compile_definitions(scene_keys_system_tests PRIVATE GRANAIR_SCENE_KEYS_LIGGGHTS)
endif()
if(GRANAIR_PYTHON_NODE)
  add_dependencies(scene_keys_system_tests python-dem-node)
  target_compile_definitions(scene_keys_system_tests PRIVATE GRANAIR_SCENE_KEYS_PYTHON)
endif()
gtest_discover_tests(scene_keys_system_tests PROPERTIES LABELS system TIMEOUT 300
                     DISCOVERY_TIMEOUT 30)

# bench/trade_study.py --quick (docs/tests.md): the study's quick mode through the real nodes,
# its CSV, table and plot, and its reference settings against Schiller-Naumann and Ergun.
# Needs Debian's python3-h5py, python3-numpy and python3-matplotlib (tools/granair.sh installs
# them). ~30 s.
execute_process(COMMAND /usr/bin/python3 -c "import h5py, numpy, matplotlib"
                RESULT_VARIABLE trade_study_modules OUTPUT_QUIET ERROR_QUIET)
if(trade_study_modules EQUAL 0)
  add_test(NAME TradeStudy.QuickModeRunsAndHoldsAgainstTheReferences
           COMMAND /usr/bin/python3 ${GRANAIR_ROOT}/tests/system/trade_study_quick_test.py
                   ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})
  set_tests_properties(TradeStudy.QuickModeRunsAndHoldsAgainstTheReferences PROPERTIES
                       LABELS system TIMEOUT 600 PASS_REGULAR_EXPRESSION "PASSED"
                       FAIL_REGULAR_EXPRESSION "FAILED")
else()
  message(STATUS "TradeStudy.QuickMode: left out (/usr/bin/python3 lacks h5py, numpy or "
                 "matplotlib)")
endif()
