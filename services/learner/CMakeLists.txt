# The learner on the robot's topics. nuno_handkerchief_environment is the paper's handkerchief
# task as a learner Environment over DDS (no torch: nuno teach links it too).
add_library(nuno_handkerchief_environment STATIC src/handkerchief_environment.cpp)
target_include_directories(nuno_handkerchief_environment PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(nuno_handkerchief_environment PUBLIC nuno_learner_env nuno_dataset nuno_scene_watch
                      nuno_skill_client nuno_common)

# nuno-learner: train, eval and plot on the robot's topics (links torch; `nuno train` and
# `nuno eval` run it).
add_executable(nuno-learner app/main.cpp app/run_support.cpp app/train.cpp app/eval.cpp app/explain.cpp app/trials.cpp)
target_link_libraries(nuno-learner PRIVATE nuno_handkerchief_environment nuno_learner nuno_curve_plot
                      opencv_core opencv_imgproc opencv_imgcodecs CLI11::CLI11)
