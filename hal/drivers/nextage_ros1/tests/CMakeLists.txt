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
