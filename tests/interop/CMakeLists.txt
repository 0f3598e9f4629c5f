# Interop: a Cyclone DDS peer (C API; idlc's output compiled as C) built from ROS 2's message
# definitions in idl/, run against nuno-hal.
find_package(CycloneDDS REQUIRED)
idlc_generate(TARGET nuno_ros2_messages_c FILES "${CMAKE_CURRENT_SOURCE_DIR}/idl/ros2_messages.idl")
add_executable(nuno_cyclone_peer cyclone_peer.c)
target_link_libraries(nuno_cyclone_peer PRIVATE nuno_ros2_messages_c CycloneDDS::ddsc m)
set_target_properties(nuno_cyclone_peer PROPERTIES C_STANDARD 11)

nuno_service_test(interop_test interop_test.cpp)
add_dependencies(interop_test nuno-hal nuno_cyclone_peer)
set_tests_properties(interop_test PROPERTIES LABELS "service;interop")
