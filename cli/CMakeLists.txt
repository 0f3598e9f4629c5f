# The `nuno` command. RobotClient is a library of its own: the service tests use it too.
add_library(nuno_robot_client STATIC robot_client.cpp)
target_include_directories(nuno_robot_client PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(nuno_robot_client PUBLIC nuno_common nuno_hal)

# nuno teach's window: its input handling is tested without a display.
add_library(nuno_teach_window STATIC teach_window.cpp)
target_include_directories(nuno_teach_window PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(nuno_teach_window PUBLIC nuno_scene_watch nuno_dataset nuno_common opencv_core
                      PRIVATE opencv_imgproc opencv_highgui)

# nuno up's unit reader and supervisor (tested on their own in tests/deploy).
add_library(nuno_supervisor STATIC units.cpp supervisor.cpp)
target_include_directories(nuno_supervisor PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(nuno_supervisor PRIVATE nuno_learner_env)  # write_file_whole

add_executable(nuno
  main.cpp
  topic_command.cpp
  topic_printers.cpp
  raw_type.cpp
  discovery.cpp
  robot_command.cpp
  image_file.cpp
  perception_command.cpp
  demo_command.cpp
  skill_command.cpp
  sim_command.cpp
  teach_command.cpp
  dataset_command.cpp
  torch_commands.cpp
  up_command.cpp)
target_link_libraries(nuno PRIVATE nuno_supervisor nuno_robot_client nuno_skill_client nuno_common nuno_dataset nuno_scene_watch nuno_task_environments nuno_teach_window CLI11::CLI11 opencv_core opencv_imgproc opencv_imgcodecs)
target_include_directories(nuno PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
target_compile_definitions(nuno PRIVATE NUNO_BUILD_UNIT_DIR="${NUNO_BUILD_UNIT_DIR}")
