include(GoogleTest)

# Settings, the check before forwarding, and the generated messages' MD5 sums (no ROS master).
add_executable(nextage_ros1_test settings_test.cpp)
target_link_libraries(nextage_ros1_test PRIVATE nuno_nextage_ros1 nuno_ros1_md5 GTest::gmock GTest::gtest_main)
target_compile_definitions(nextage_ros1_test PRIVATE
  NUNO_URDF_PATH="${CMAKE_SOURCE_DIR}/deploy/urdf/nextage.urdf")
gtest_discover_tests(nextage_ros1_test DISCOVERY_TIMEOUT 30)

# The MD5 sums as roscpp sees them, from a C++17 file that includes the generated headers.
add_library(nuno_ros1_md5 STATIC md5_ros.cpp)
add_dependencies(nuno_ros1_md5 nuno_ros1_msgs)
set_target_properties(nuno_ros1_md5 PROPERTIES CXX_STANDARD 17)
target_include_directories(nuno_ros1_md5 PRIVATE "${NUNO_ROS1_MSG_DIR}/include")

# The robot going away and coming back: the emulator on a rosmaster the test starts.
add_executable(robot_faults_test robot_faults_test.cpp)
target_link_libraries(robot_faults_test PRIVATE nuno_nextage_ros1 nuno_test_support GTest::gmock GTest::gtest_main)
target_compile_definitions(robot_faults_test PRIVATE NUNO_URDF_PATH="${CMAKE_SOURCE_DIR}/deploy/urdf/nextage.urdf"
                                                     NUNO_BIN_DIR="${NUNO_BINARY_BIN_DIR}")
add_dependencies(robot_faults_test nuno-nextage-emulator)
gtest_discover_tests(robot_faults_test DISCOVERY_TIMEOUT 30 PROPERTIES LABELS "hal" TIMEOUT 120)
