# The simulated NEXTAGE (Simbody + OpenCV), registered as the "sim" driver.
add_library(nuno_sim STATIC
  src/sim_driver.cpp
  src/sim_settings.cpp
  src/urdf_multibody.cpp
  src/inverse_dynamics.cpp
  src/renderer.cpp
  src/cloth.cpp
  src/cloth_view.cpp
  src/garment.cpp)
target_include_directories(nuno_sim PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(nuno_sim
  PUBLIC nuno_hal Eigen3::Eigen
  PRIVATE ${Simbody_LIBRARIES} urdfdom::urdfdom_model opencv_core opencv_imgproc Threads::Threads)
target_include_directories(nuno_sim SYSTEM PRIVATE ${Simbody_INCLUDE_DIR})
# Debian's Simbody is built without NDEBUG: its users must be too, or class layouts differ.
target_compile_options(nuno_sim PRIVATE -UNDEBUG)
set_target_properties(nuno_sim PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_subdirectory(tests)
add_subdirectory(bench)
add_subdirectory(tasks)
