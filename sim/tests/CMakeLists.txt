# Unit tests of the simulation module: the Simbody model against the URDF kinematics, the
# renderer, the sim driver's control, clocks and camera, and the cloth solver.
add_executable(nuno_sim_tests
  urdf_multibody_test.cpp
  renderer_test.cpp
  sim_driver_test.cpp
  cloth_test.cpp
  garment_test.cpp)
target_link_libraries(nuno_sim_tests PRIVATE nuno_sim nuno_hal ${Simbody_LIBRARIES} opencv_core GTest::gtest_main)
target_include_directories(nuno_sim_tests PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/../src")
target_include_directories(nuno_sim_tests SYSTEM PRIVATE ${Simbody_INCLUDE_DIR})
target_compile_options(nuno_sim_tests PRIVATE -UNDEBUG)
target_compile_definitions(nuno_sim_tests PRIVATE NUNO_URDF_PATH="${CMAKE_SOURCE_DIR}/deploy/urdf/nextage.urdf")
include(GoogleTest)
gtest_discover_tests(nuno_sim_tests DISCOVERY_TIMEOUT 30)
