# nuno-skills: SkillRequest -> IK (KDL from the URDF) -> trajectories and gripper commands
# to nuno-hal. The planner is a library without DDS (nuno_skills), so tests and benchmarks
# use it directly.
find_package(orocos_kdl REQUIRED)
# Not find_package(kdl_parser): Debian's config pulls in urdf -> pluginlib -> ament, which
# needs a ROS Python environment. The library and its header are all we use.
find_library(KDL_PARSER_LIBRARY kdl_parser REQUIRED)
find_path(KDL_PARSER_INCLUDE_DIR kdl_parser/kdl_parser.hpp REQUIRED)

add_library(nuno_skills STATIC
  src/arm_kinematics.cpp
  src/pick_place_planner.cpp
  src/tool_paths.cpp
  src/fold_planner.cpp)
target_include_directories(nuno_skills PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_include_directories(nuno_skills SYSTEM PRIVATE ${orocos_kdl_INCLUDE_DIRS} ${KDL_PARSER_INCLUDE_DIR})
target_link_libraries(nuno_skills PUBLIC nuno_hal Eigen3::Eigen PRIVATE ${orocos_kdl_LIBRARIES} ${KDL_PARSER_LIBRARY})

# The requester's side over DDS (CLI, tests, benchmarks, later the learner).
add_library(nuno_skill_client STATIC src/skill_client.cpp)
target_include_directories(nuno_skill_client PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(nuno_skill_client PUBLIC nuno_common)

add_executable(nuno-skills main.cpp skills_service.cpp)
target_link_libraries(nuno-skills PRIVATE nuno_skills nuno_robot_client nuno_common CLI11::CLI11)

add_subdirectory(tests)

# Figures for docs/skills.md and docs/benchmarks.md; built, never run by ctest.
add_executable(nuno_skills_bench bench/skills_bench.cpp bench/skills_dds_bench.cpp)
target_link_libraries(nuno_skills_bench PRIVATE nuno_skills nuno_skill_client nuno_test_support CLI11::CLI11)
target_compile_definitions(nuno_skills_bench PRIVATE NUNO_SKILLS_BENCH_DDS NUNO_BIN_DIR="${NUNO_BINARY_BIN_DIR}"
  NUNO_URDF_PATH="${CMAKE_CURRENT_SOURCE_DIR}/../../deploy/urdf/nextage.urdf")
add_dependencies(nuno_skills_bench nuno-hal nuno-skills)
