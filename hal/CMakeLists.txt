# The hardware abstraction: robot model from the URDF, validation, lifecycle, registry,
# the fake driver. No DDS and no simulation in here.
add_library(nuno_hal STATIC
  src/robot_model.cpp
  src/kinematics.cpp
  src/trajectory.cpp
  src/driver.cpp
  src/registry.cpp
  src/fake_driver.cpp
  src/timed_gripper.cpp)
target_include_directories(nuno_hal PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(nuno_hal PUBLIC Eigen3::Eigen urdfdom::urdfdom_model PRIVATE PkgConfig::TINYXML2)
set_target_properties(nuno_hal PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_subdirectory(tests)

# The real robot's driver: ROS 1 inside, so a module of its own (it builds on nuno_hal).
if(NUNO_NEXTAGE_ROS1)
  add_subdirectory(drivers/nextage_ros1)
endif()
