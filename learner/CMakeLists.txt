# The GA-GAIL learner as a library: the environment interface, demonstrations, EDPN
# (tabular and network), DQN, discriminators and the Algorithm 1 trainer. No DDS in here.
#
# nuno_learner_env: what an environment implementation needs (the Environment interface,
# demonstrations and goal labels, the toy corridor) and write_file_whole (files.hpp, which
# the services and the CLI use too); no torch, so the benchmark tasks in sim/tasks and a DDS
# environment can build without it.
# nuno_learner: everything, torch a private dependency: no public header includes it, and
# only torch_nets.cpp, discriminators.cpp, generators.cpp and grad_cam.cpp compile against it
# (each costs about a minute and 1 GB to compile).
find_package(Torch REQUIRED)

add_library(nuno_learner_env STATIC
  src/files.cpp
  src/environment.cpp
  src/toy_corridor.cpp
  src/demonstrations.cpp)
target_include_directories(nuno_learner_env PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
set_target_properties(nuno_learner_env PROPERTIES POSITION_INDEPENDENT_CODE ON)

# nuno_dataset: datasets recorded on the robot (PNG + JSON), for nuno teach, nuno dataset,
# nuno train and the learner service; no torch, so the nuno command links it.
add_library(nuno_dataset STATIC src/dataset.cpp)
target_link_libraries(nuno_dataset PUBLIC nuno_learner_env opencv_core PRIVATE opencv_imgproc opencv_imgcodecs
                      nlohmann_json::nlohmann_json)
set_target_properties(nuno_dataset PROPERTIES POSITION_INDEPENDENT_CODE ON)

# nuno_curve_plot: learning curves as PNG (OpenCV drawing), for nuno-experiment and nuno train.
add_library(nuno_curve_plot STATIC src/curve_plot.cpp)
target_include_directories(nuno_curve_plot PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(nuno_curve_plot PRIVATE nuno_learner_env opencv_core opencv_imgproc opencv_imgcodecs)

add_library(nuno_learner STATIC
  src/edpn_math.cpp
  src/tabular_edpn.cpp
  src/torch_nets.cpp
  src/kernels.cpp
  src/discriminators.cpp
  src/generators.cpp
  src/grad_cam.cpp
  src/ga_gail.cpp)
target_include_directories(nuno_learner PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(nuno_learner PUBLIC nuno_learner_env PRIVATE torch Eigen3::Eigen ${CMAKE_DL_LIBS})
set_target_properties(nuno_learner PROPERTIES POSITION_INDEPENDENT_CODE ON)
# Loops that replace chains of torch's ops (the optimiser step, observations as input): vectorised
# (-O3, sqrt without errno) and with no multiply-add fused that torch's ops round separately
# (-ffp-contract=off), so they match those ops bit for bit.
set_source_files_properties(src/kernels.cpp PROPERTIES COMPILE_OPTIONS "-O3;-fno-math-errno;-ffp-contract=off")

add_subdirectory(tests)
add_subdirectory(bench)
