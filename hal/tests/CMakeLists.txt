# Unit tests of the HAL module (model, validation, kinematics, lifecycle, registry).
include(GoogleTest)

add_executable(nuno_hal_tests
  robot_model_test.cpp
  kinematics_test.cpp
  trajectory_test.cpp
  driver_test.cpp)
target_link_libraries(nuno_hal_tests PRIVATE nuno_hal GTest::gmock GTest::gtest_main)
# Relative to this folder, so the path holds whichever project includes hal/.
target_compile_definitions(nuno_hal_tests PRIVATE
  NUNO_URDF_PATH="${CMAKE_CURRENT_SOURCE_DIR}/../../deploy/urdf/nextage.urdf")
gtest_discover_tests(nuno_hal_tests DISCOVERY_MODE PRE_TEST PROPERTIES LABELS "hal;unit")
