# nuno-perception: grasp candidates from the head camera (docs/perception.md).
# nuno_perception is the image processing alone (OpenCV + Eigen, no DDS), so that tests and
# benchmarks run it on rendered images; the service links it with nuno_common, never nuno_sim.
add_library(nuno_perception STATIC src/camera_model.cpp src/grasp_detector.cpp src/fold_lines.cpp)
target_include_directories(nuno_perception PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(nuno_perception PUBLIC Eigen3::Eigen opencv_core PRIVATE opencv_imgproc)
set_target_properties(nuno_perception PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The consumer's side over DDS: images and candidates paired by stamp (CLI, learner, teach).
add_library(nuno_scene_watch STATIC src/scene_watch.cpp)
target_include_directories(nuno_scene_watch PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(nuno_scene_watch PUBLIC nuno_common opencv_core)

add_executable(nuno-perception main.cpp perception_service.cpp)
target_link_libraries(nuno-perception PRIVATE nuno_perception nuno_common CLI11::CLI11)

# Unit tests on images the simulator's renderer draws (tests may use nuno_sim; the service may not).
add_executable(nuno_perception_tests tests/camera_model_test.cpp tests/grasp_detector_test.cpp tests/fold_lines_test.cpp tests/scene.cpp)
target_link_libraries(nuno_perception_tests PRIVATE nuno_perception nuno_sim nuno_hal opencv_imgproc opencv_imgcodecs GTest::gtest_main)
target_compile_definitions(nuno_perception_tests PRIVATE NUNO_URDF_PATH="${CMAKE_SOURCE_DIR}/deploy/urdf/nextage.urdf")
include(GoogleTest)
gtest_discover_tests(nuno_perception_tests DISCOVERY_TIMEOUT 30)

# Benchmarks measure, tests assert: built, never run by ctest (figures in docs/benchmarks.md).
add_executable(nuno_perception_bench bench/perception_bench.cpp tests/scene.cpp)
target_link_libraries(nuno_perception_bench PRIVATE nuno_perception nuno_sim nuno_hal CLI11::CLI11)
target_include_directories(nuno_perception_bench PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/tests")
target_compile_definitions(nuno_perception_bench PRIVATE NUNO_URDF_PATH="${CMAKE_SOURCE_DIR}/deploy/urdf/nextage.urdf")
