# The learner on the robot's topics. nuno_handkerchief_environment is the paper's handkerchief
# task as a learner Environment over DDS (no torch: nuno teach links it too).
add_library(nuno_handkerchief_environment STATIC src/handkerchief_environment.cpp)
target_include_directories(nuno_handkerchief_environment PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(nuno_handkerchief_environment PUBLIC nuno_learner_env nuno_dataset nuno_scene_watch
                      nuno_skill_client nuno_common)

# nuno-train: the trainer on the robot's topics (links torch; `nuno train` runs it).
add_executable(nuno-train train_main.cpp)
target_link_libraries(nuno-train PRIVATE nuno_handkerchief_environment nuno_learner CLI11::CLI11)
