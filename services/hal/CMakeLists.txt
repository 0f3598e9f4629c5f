# nuno-hal: the only process that owns a robot driver.
add_executable(nuno-hal main.cpp hal_service.cpp)
target_link_libraries(nuno-hal PRIVATE nuno_common nuno_hal nuno_sim CLI11::CLI11)
