# nextage-ros1: the HAL driver of the real NEXTAGE Open through its ROS 1 bridge, and the
# robot emulator that serves the same ROS 1 interface for tests (docs/nextage-ros1.md).
#
# Two languages of C++ here: Debian's roscpp 1.15 headers use std::allocator::rebind, which
# C++20 removed, so every file that includes a ROS header is C++17 and includes no nuno
# header (those need C++20). The *_ros.cpp files are that side; their headers
# (robot_link.hpp, bridge_server.hpp, ros1_types.hpp) are plain C++17 with no ROS types.
pkg_check_modules(ROS1 REQUIRED IMPORTED_TARGET roscpp actionlib)

# control_msgs and hrpsys_ros_bridge are not packaged for Debian: their headers come from
# their definitions (definitions/), by genaction and gencpp as catkin would run them, so that
# their MD5 sums match the robot's.
set(NUNO_ROS1_MSG_DIR "${CMAKE_CURRENT_BINARY_DIR}/ros1_msgs")
set(NUNO_ROS1_DEFINITIONS "${CMAKE_CURRENT_SOURCE_DIR}/definitions")
find_program(NUNO_DEBIAN_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)  # genmsg is Debian's
set(control_msgs_names FollowJointTrajectoryAction FollowJointTrajectoryActionGoal FollowJointTrajectoryActionResult
    FollowJointTrajectoryActionFeedback FollowJointTrajectoryGoal FollowJointTrajectoryResult
    FollowJointTrajectoryFeedback)
set(ros1_msg_files "${NUNO_ROS1_DEFINITIONS}/control_msgs/JointTolerance.msg")
set(ros1_headers "${NUNO_ROS1_MSG_DIR}/include/control_msgs/JointTolerance.h"
                 "${NUNO_ROS1_MSG_DIR}/include/hrpsys_ros_bridge/MotorStates.h")
foreach(name IN LISTS control_msgs_names)
  list(APPEND ros1_msg_files "${NUNO_ROS1_MSG_DIR}/action_msg/${name}.msg")
  list(APPEND ros1_headers "${NUNO_ROS1_MSG_DIR}/include/control_msgs/${name}.h")
endforeach()
set(gencpp_search -Icontrol_msgs:${NUNO_ROS1_MSG_DIR}/action_msg -Icontrol_msgs:${NUNO_ROS1_DEFINITIONS}/control_msgs
    -Istd_msgs:/usr/share/std_msgs/msg -Itrajectory_msgs:/usr/share/trajectory_msgs/msg
    -Iactionlib_msgs:/usr/share/actionlib_msgs/msg -Igeometry_msgs:/usr/share/geometry_msgs/msg)
set(gencpp_commands)
foreach(file IN LISTS ros1_msg_files)
  list(APPEND gencpp_commands COMMAND "${NUNO_DEBIAN_PYTHON3}" /usr/lib/gencpp/gen_cpp.py "${file}" -p control_msgs
       -o "${NUNO_ROS1_MSG_DIR}/include/control_msgs" -e /usr/share/gencpp ${gencpp_search})
endforeach()
add_custom_command(
  OUTPUT ${ros1_headers}
  COMMAND "${CMAKE_COMMAND}" -E make_directory "${NUNO_ROS1_MSG_DIR}/action_msg"
  COMMAND "${NUNO_DEBIAN_PYTHON3}" /usr/lib/actionlib_msgs/genaction.py -o "${NUNO_ROS1_MSG_DIR}/action_msg"
          "${NUNO_ROS1_DEFINITIONS}/control_msgs/FollowJointTrajectory.action"
  ${gencpp_commands}
  COMMAND "${NUNO_DEBIAN_PYTHON3}" /usr/lib/gencpp/gen_cpp.py "${NUNO_ROS1_DEFINITIONS}/hrpsys_ros_bridge/MotorStates.msg"
          -p hrpsys_ros_bridge -o "${NUNO_ROS1_MSG_DIR}/include/hrpsys_ros_bridge" -e /usr/share/gencpp
          -Istd_msgs:/usr/share/std_msgs/msg
  DEPENDS "${NUNO_ROS1_DEFINITIONS}/control_msgs/FollowJointTrajectory.action"
          "${NUNO_ROS1_DEFINITIONS}/control_msgs/JointTolerance.msg"
          "${NUNO_ROS1_DEFINITIONS}/hrpsys_ros_bridge/MotorStates.msg"
  COMMENT "gencpp: control_msgs/FollowJointTrajectory, hrpsys_ros_bridge/MotorStates"
  VERBATIM)
add_custom_target(nuno_ros1_msgs DEPENDS ${ros1_headers})

# The ROS 1 side (C++17): the client link the driver uses, the server the emulator uses.
add_library(nuno_ros1_link STATIC src/ros_runtime_ros.cpp src/robot_link_ros.cpp src/bridge_server_ros.cpp)
add_dependencies(nuno_ros1_link nuno_ros1_msgs)
set_target_properties(nuno_ros1_link PROPERTIES CXX_STANDARD 17 POSITION_INDEPENDENT_CODE ON)
target_include_directories(nuno_ros1_link PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/src" "${CMAKE_CURRENT_SOURCE_DIR}/include"
                           PRIVATE "${NUNO_ROS1_MSG_DIR}/include")
target_link_libraries(nuno_ros1_link PUBLIC Threads::Threads PRIVATE PkgConfig::ROS1)

# The driver (C++20, no ROS header).
add_library(nuno_nextage_ros1 STATIC src/nextage_ros1_driver.cpp src/settings.cpp)
target_include_directories(nuno_nextage_ros1 PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(nuno_nextage_ros1 PUBLIC nuno_hal PRIVATE nuno_ros1_link)

# The robot emulator: a NEXTAGE bridge in a box, over the fake or the simulated robot.
add_executable(nuno-nextage-emulator emulator/main.cpp)
target_link_libraries(nuno-nextage-emulator PRIVATE nuno_nextage_ros1 nuno_sim nuno_ros1_link CLI11::CLI11)
target_compile_definitions(nuno-nextage-emulator PRIVATE NUNO_DEFAULT_URDF="${NUNO_SOURCE_DEPLOY_DIR}/urdf/nextage.urdf")

add_subdirectory(tests)

# Benchmarks measure, tests assert: built, never run by ctest (docs/benchmarks.md).
add_executable(nuno_ros1_bench bench/ros1_bench.cpp)
target_link_libraries(nuno_ros1_bench PRIVATE nuno_nextage_ros1 nuno_test_support)
target_compile_definitions(nuno_ros1_bench PRIVATE NUNO_BIN_DIR="${NUNO_BINARY_BIN_DIR}"
                                                   NUNO_URDF_PATH="${NUNO_SOURCE_DEPLOY_DIR}/urdf/nextage.urdf")
add_dependencies(nuno_ros1_bench nuno-nextage-emulator)
