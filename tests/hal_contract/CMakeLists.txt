# The HAL contract suite: the same tests against every driver (fake, sim, nextage-ros1).
# To add a driver: link its library here and add one line to drivers_under_test() in
# hal_contract_test.cpp.
include(GoogleTest)

add_executable(hal_contract_test hal_contract_test.cpp)
target_link_libraries(hal_contract_test PRIVATE nuno_hal nuno_sim GTest::gmock GTest::gtest_main)
target_compile_definitions(hal_contract_test PRIVATE
  NUNO_URDF_PATH="${CMAKE_CURRENT_SOURCE_DIR}/../../deploy/urdf/nextage.urdf")
if(NUNO_NEXTAGE_ROS1)
  # nextage-ros1 runs against the robot emulator on a rosmaster the test starts.
  target_link_libraries(hal_contract_test PRIVATE nuno_nextage_ros1 nuno_test_support)
  target_compile_definitions(hal_contract_test PRIVATE NUNO_HAVE_NEXTAGE_ROS1=1 NUNO_BIN_DIR="${NUNO_BINARY_BIN_DIR}")
  add_dependencies(hal_contract_test nuno-nextage-emulator)
endif()
gtest_discover_tests(hal_contract_test DISCOVERY_MODE PRE_TEST PROPERTIES LABELS "hal;contract"
  DISCOVERY_TIMEOUT 30)
