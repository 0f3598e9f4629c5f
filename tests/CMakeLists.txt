# Cross-module, service and CLI tests. Unit tests sit beside their module (hal/tests, sim/tests).
add_subdirectory(hal_contract)

add_library(nuno_test_support STATIC support/child_process.cpp support/simulated_robot.cpp)
target_include_directories(nuno_test_support PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/support")
target_compile_definitions(nuno_test_support PRIVATE NUNO_BIN_DIR="${NUNO_BINARY_BIN_DIR}")

# Each service test binary runs as one ctest test (not one per case): its cases share one
# nuno-hal on one private DDS domain, and parallel ctest jobs never share a domain.
function(nuno_service_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE nuno_robot_client nuno_test_support GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE NUNO_BIN_DIR="${NUNO_BINARY_BIN_DIR}")
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS "service" TIMEOUT 600)
endfunction()

nuno_service_test(hal_service_test service/hal_service_test.cpp)
add_dependencies(hal_service_test nuno-hal nuno)

nuno_service_test(cli_test service/cli_test.cpp)
target_link_libraries(cli_test PRIVATE opencv_core opencv_imgproc opencv_imgcodecs)
add_dependencies(cli_test nuno-hal nuno)

nuno_service_test(demo_test service/demo_test.cpp)
target_link_libraries(demo_test PRIVATE opencv_core opencv_imgcodecs)
add_dependencies(demo_test nuno-hal nuno)

nuno_service_test(perception_test service/perception_test.cpp)
target_link_libraries(perception_test PRIVATE opencv_core opencv_imgcodecs)
add_dependencies(perception_test nuno-hal nuno-perception nuno)

nuno_service_test(skills_test service/skills_test.cpp)
target_link_libraries(skills_test PRIVATE nuno_skill_client)
add_dependencies(skills_test nuno-hal nuno-skills)

nuno_service_test(fold_test service/fold_test.cpp)
target_link_libraries(fold_test PRIVATE nuno_skill_client)
add_dependencies(fold_test nuno-hal nuno-perception nuno-skills)

nuno_service_test(handkerchief_test service/handkerchief_test.cpp)
target_link_libraries(handkerchief_test PRIVATE nlohmann_json::nlohmann_json opencv_core opencv_imgcodecs)
target_compile_definitions(handkerchief_test PRIVATE NUNO_ARTIFACT_DIR="${CMAKE_BINARY_DIR}/artifacts")
add_dependencies(handkerchief_test nuno-hal nuno-perception nuno-skills nuno)

nuno_service_test(up_test service/up_test.cpp)
target_link_libraries(up_test PRIVATE nuno_supervisor)
add_dependencies(up_test nuno-hal nuno-perception nuno-skills nuno-learner nuno)
target_compile_definitions(up_test PRIVATE NUNO_DEPLOY_DIR="${CMAKE_SOURCE_DIR}/deploy")
if(NUNO_NEXTAGE_ROS1)
  # `nuno up robot` against the robot emulator (a case of its own, skipped without it).
  target_compile_definitions(up_test PRIVATE NUNO_HAVE_NEXTAGE_ROS1=1)
  add_dependencies(up_test nuno-nextage-emulator)
endif()

if(NUNO_NEXTAGE_ROS1)
  # The driver swap with the robot emulator standing in for the robot (docs/nextage-ros1.md).
  nuno_service_test(robot_driver_test service/robot_driver_test.cpp)
  target_link_libraries(robot_driver_test PRIVATE nlohmann_json::nlohmann_json)
  target_compile_definitions(robot_driver_test PRIVATE NUNO_DEPLOY_DIR="${CMAKE_SOURCE_DIR}/deploy")
  add_dependencies(robot_driver_test nuno-hal nuno-perception nuno-skills nuno nuno-learner nuno-nextage-emulator)
endif()

# Peers that die without a goodbye (kill -9) must not make nuno-hal undiscoverable.
add_test(NAME dead_peers_test COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/service/dead_peers.sh" "${NUNO_BINARY_BIN_DIR}"
                                      "${CMAKE_SOURCE_DIR}/deploy")
set_tests_properties(dead_peers_test PROPERTIES LABELS "service" TIMEOUT 300)

# Benchmarks measure, tests assert: nuno_dds_bench is built, never run by ctest.
# Its figures go to docs/benchmarks.md with the command that reproduces them.
add_executable(nuno_dds_bench bench/dds_bench.cpp)
target_link_libraries(nuno_dds_bench PRIVATE nuno_common nuno_test_support CLI11::CLI11)
target_compile_definitions(nuno_dds_bench PRIVATE NUNO_BIN_DIR="${NUNO_BINARY_BIN_DIR}")
add_dependencies(nuno_dds_bench nuno-hal)

add_subdirectory(interop)

# The nuno command on files only (no DDS): runs in a second.
add_executable(dataset_cli_test cli/dataset_cli_test.cpp)
target_link_libraries(dataset_cli_test PRIVATE nuno_dataset nuno_test_support opencv_core GTest::gtest_main)
target_compile_definitions(dataset_cli_test PRIVATE NUNO_BIN_DIR="${NUNO_BINARY_BIN_DIR}")
add_dependencies(dataset_cli_test nuno)
add_test(NAME dataset_cli_test COMMAND dataset_cli_test)

# nuno teach's window, driven without a display.
add_executable(teach_window_test cli/teach_window_test.cpp)
target_link_libraries(teach_window_test PRIVATE nuno_teach_window opencv_core GTest::gtest_main)
include(GoogleTest)
gtest_discover_tests(teach_window_test DISCOVERY_TIMEOUT 30)

nuno_service_test(handkerchief_environment_test service/handkerchief_environment_test.cpp)
target_link_libraries(handkerchief_environment_test PRIVATE nuno_task_environments opencv_core)
add_dependencies(handkerchief_environment_test nuno-hal nuno-perception nuno-skills)

nuno_service_test(folding_environment_test service/folding_environment_test.cpp)
target_link_libraries(folding_environment_test PRIVATE nuno_task_environments)
add_dependencies(folding_environment_test nuno-hal nuno-perception nuno-skills)

nuno_service_test(teach_test service/teach_test.cpp)
target_link_libraries(teach_test PRIVATE nuno_dataset)
add_dependencies(teach_test nuno-hal nuno-perception nuno-skills nuno)

nuno_service_test(train_test service/train_test.cpp)
add_dependencies(train_test nuno-hal nuno-perception nuno-skills nuno nuno-learner)

# deploy/: the units verify clean, the profiles differ only in the HAL's driver line, and
# nuno up's unit reader and supervisor (shell services, no DDS).
add_test(NAME deploy_check COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/deploy/check_deploy.sh" "${CMAKE_SOURCE_DIR}"
                                   "${CMAKE_BINARY_DIR}")
add_executable(supervisor_test deploy/supervisor_test.cpp)
target_link_libraries(supervisor_test PRIVATE nuno_supervisor nuno_test_support GTest::gtest_main)
target_compile_definitions(supervisor_test PRIVATE NUNO_BIN_DIR="${NUNO_BINARY_BIN_DIR}"
                                                   NUNO_BUILD_UNIT_DIR="${NUNO_BUILD_UNIT_DIR}")
add_dependencies(supervisor_test nuno)
add_test(NAME supervisor_test COMMAND supervisor_test)

add_subdirectory(fuzz)
