# Unit tests of the planner: IK against hal's independent forward kinematics, limits,
# refusals, and every planned trajectory through hal's validator.
include(GoogleTest)

add_executable(nuno_skills_tests arm_kinematics_test.cpp pick_place_planner_test.cpp fold_planner_test.cpp)
target_link_libraries(nuno_skills_tests PRIVATE nuno_skills GTest::gtest_main)
target_compile_definitions(nuno_skills_tests PRIVATE
  NUNO_URDF_PATH="${CMAKE_CURRENT_SOURCE_DIR}/../../../deploy/urdf/nextage.urdf")
gtest_discover_tests(nuno_skills_tests DISCOVERY_MODE PRE_TEST PROPERTIES LABELS "skills;unit")
