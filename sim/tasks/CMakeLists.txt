# The paper's simulation benchmarks (section "Simulation") as in-process learner
# environments: the 2-DoF twice-reaching task and the pick-and-place task. They need only the learner's environment
# interface (nuno_learner_env, no torch); the experiment program links nuno_learner.
add_library(nuno_sim_tasks STATIC
  src/twice_reaching.cpp
  src/pick_and_place.cpp)
target_include_directories(nuno_sim_tasks PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(nuno_sim_tasks PUBLIC nuno_learner_env)
set_target_properties(nuno_sim_tasks PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_executable(nuno_sim_tasks_tests tests/twice_reaching_test.cpp tests/pick_and_place_test.cpp)
target_link_libraries(nuno_sim_tasks_tests PRIVATE nuno_sim_tasks GTest::gtest_main)
include(GoogleTest)
gtest_discover_tests(nuno_sim_tasks_tests DISCOVERY_TIMEOUT 30)

# Environment steps per second with rendering (a figure, not a test).
add_executable(nuno_sim_tasks_bench bench/tasks_bench.cpp)
target_link_libraries(nuno_sim_tasks_bench PRIVATE nuno_sim_tasks)

# One learning run on a task (method, seed, demonstrations, CSV, checkpoints): how runs
# are made until `nuno experiment run` exists.
add_executable(nuno_sim_task_experiment apps/task_experiment.cpp)
target_link_libraries(nuno_sim_task_experiment PRIVATE nuno_sim_tasks nuno_learner CLI11::CLI11)
