# Benchmark of the simulation: real-time factor of the full robot and the camera's frame time.
add_executable(nuno_sim_bench sim_bench.cpp)
target_link_libraries(nuno_sim_bench PRIVATE nuno_sim nuno_hal CLI11::CLI11 ${Simbody_LIBRARIES} opencv_core opencv_imgproc opencv_imgcodecs)
target_include_directories(nuno_sim_bench PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/../src")
target_include_directories(nuno_sim_bench SYSTEM PRIVATE ${Simbody_INCLUDE_DIR})
target_compile_options(nuno_sim_bench PRIVATE -UNDEBUG)
target_compile_definitions(nuno_sim_bench PRIVATE NUNO_URDF_PATH="${CMAKE_SOURCE_DIR}/deploy/urdf/nextage.urdf")
target_include_directories(nuno_sim_bench PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/../tests")
