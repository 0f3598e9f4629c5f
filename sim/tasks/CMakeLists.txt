# The paper's simulation benchmarks (section "Simulation") as in-process learner
# environments: the 2-DoF twice-reaching task and the pick-and-place task. They need only the learner's environment
# interface (nuno_learner_env, no torch); nuno_sim_experiment and nuno-experiment link nuno_learner.
add_library(nuno_sim_tasks STATIC
  src/twice_reaching.cpp
  src/pick_and_place.cpp
  src/rl_demonstrator.cpp)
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

# Runs on the tasks (task_run.hpp: one run, the normalised score) and experiments of
# methods x seeds from an INI config (experiment.hpp: CSVs, checkpoints, curves.png). Links
# torch through nuno_learner and nuno_common for ConfigFile; the nuno CLI does not link
# this: `nuno experiment` execs nuno-experiment.
add_library(nuno_sim_experiment STATIC
  src/task_run.cpp
  src/experiment_config.cpp
  src/experiment.cpp
  src/learning_curves.cpp)
target_include_directories(nuno_sim_experiment PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(nuno_sim_experiment
  PUBLIC nuno_sim_tasks nuno_learner
  PRIVATE nuno_common nuno_curve_plot)

add_executable(nuno-experiment apps/nuno_experiment.cpp)
target_link_libraries(nuno-experiment PRIVATE nuno_sim_experiment nuno_common CLI11::CLI11)

add_executable(nuno_sim_experiment_tests tests/experiment_test.cpp tests/rl_demonstrator_test.cpp)
target_link_libraries(nuno_sim_experiment_tests PRIVATE nuno_sim_experiment nuno_common opencv_core opencv_imgcodecs GTest::gtest_main)
target_compile_definitions(nuno_sim_experiment_tests PRIVATE NUNO_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(nuno_sim_experiment_tests DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")

# `nuno experiment ...` execs nuno-experiment from nuno's own folder with the arguments as given.
add_test(NAME nuno_experiment_command_passes_arguments_through COMMAND $<TARGET_FILE:nuno> experiment run /nonexistent.conf)
set_tests_properties(nuno_experiment_command_passes_arguments_through PROPERTIES
  PASS_REGULAR_EXPRESSION "nuno-experiment: /nonexistent.conf: no such experiment config \\(fix:")
# A single run's --perfect-exploration without rl perfect demonstrations is refused with the fix,
# as the experiment config's key is (ExperimentConfig.BadLinesNameFileLineAndFix).
add_test(NAME nuno_experiment_single_refuses_perfect_exploration_without_perfect_demonstrations
  COMMAND $<TARGET_FILE:nuno-experiment> single --task pick-and-place --perfect-exploration 0.1 --iterations 1)
set_tests_properties(nuno_experiment_single_refuses_perfect_exploration_without_perfect_demonstrations PROPERTIES
  PASS_REGULAR_EXPRESSION "perfect demonstrations only \\(fix: add --demonstrations perfect")
# A real-valued option that is not a finite number is refused, not read as "not given".
add_test(NAME nuno_experiment_single_refuses_a_nan_eta
  COMMAND $<TARGET_FILE:nuno-experiment> single --task pick-and-place --eta nan --iterations 1)
set_tests_properties(nuno_experiment_single_refuses_a_nan_eta PROPERTIES
  PASS_REGULAR_EXPRESSION "--eta: nan is not a finite number \\(fix: give a number")
# --draw-step-count on a task without a step count is refused with the fix, as the config's
# draw_step_count is (ExperimentConfig.BadLinesNameFileLineAndFix).
add_test(NAME nuno_experiment_single_refuses_a_step_count_on_pick_and_place
  COMMAND $<TARGET_FILE:nuno-experiment> single --task pick-and-place --draw-step-count --iterations 1)
set_tests_properties(nuno_experiment_single_refuses_a_step_count_on_pick_and_place PROPERTIES
  PASS_REGULAR_EXPRESSION "task pick-and-place has no step count to draw \\(fix: drop --draw-step-count")
# run --methods names a share of the config's runs: a method outside it is refused, naming the
# config's methods (TinyExperiment.AShareOutsideTheConfigIsRefusedNamingTheConfigsList).
add_test(NAME nuno_experiment_run_refuses_a_method_outside_the_config
  COMMAND $<TARGET_FILE:nuno-experiment> run ${CMAKE_SOURCE_DIR}/docs/results/pick-and-place-imperfect-160.conf
          --methods nac)
set_tests_properties(nuno_experiment_run_refuses_a_method_outside_the_config PROPERTIES
  PASS_REGULAR_EXPRESSION "method nac is not among the methods of .*pick-and-place-imperfect-160.conf \\(ga-gail, gail-edpn, ga-gail-dqn, bc; fix:")
