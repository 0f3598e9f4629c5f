# nuno-hal: the only process that owns a robot driver.
add_executable(nuno-hal main.cpp hal_service.cpp)
target_link_libraries(nuno-hal PRIVATE nuno_common nuno_hal nuno_sim nuno_learner_env CLI11::CLI11)
if(NUNO_NEXTAGE_ROS1)
  target_link_libraries(nuno-hal PRIVATE nuno_nextage_ros1)
  target_compile_definitions(nuno-hal PRIVATE NUNO_HAVE_NEXTAGE_ROS1=1)
endif()
