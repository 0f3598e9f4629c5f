# The learner on the robot's topics. nuno_task_environments are the paper's handkerchief and
# folding tasks as learner Environments over DDS (no torch: nuno teach links them too).
add_library(nuno_task_environments STATIC src/handkerchief_environment.cpp src/folding_environment.cpp)
target_include_directories(nuno_task_environments PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(nuno_task_environments PUBLIC nuno_learner_env nuno_dataset nuno_scene_watch
                      nuno_skill_client nuno_common)

# nuno-learner: train, eval and plot on the robot's topics (links torch; `nuno train` and
# `nuno eval` run it).
add_executable(nuno-learner app/main.cpp app/run_support.cpp app/train.cpp app/eval.cpp app/explain.cpp app/task.cpp app/trials.cpp)
target_link_libraries(nuno-learner PRIVATE nuno_task_environments nuno_learner nuno_curve_plot
                      opencv_core opencv_imgproc opencv_imgcodecs CLI11::CLI11)
