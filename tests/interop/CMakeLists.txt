# Interop: a Cyclone DDS peer (C API; idlc's output compiled as C) built from ROS 2's message
# definitions and nuno's published layouts in idl/, run against the services.
find_package(CycloneDDS REQUIRED)
idlc_generate(TARGET nuno_interop_messages_c FILES "${CMAKE_CURRENT_SOURCE_DIR}/idl/ros2_messages.idl"
              "${CMAKE_CURRENT_SOURCE_DIR}/idl/nuno_messages.idl" INCLUDES "${CMAKE_CURRENT_SOURCE_DIR}/idl")
add_executable(nuno_cyclone_peer cyclone_peer.c)
target_link_libraries(nuno_cyclone_peer PRIVATE nuno_interop_messages_c CycloneDDS::ddsc m)
set_target_properties(nuno_cyclone_peer PROPERTIES C_STANDARD 11)

nuno_service_test(interop_test interop_test.cpp)
add_dependencies(interop_test nuno-hal nuno-perception nuno-skills nuno_cyclone_peer)
set_tests_properties(interop_test PROPERTIES LABELS "service;interop")

# Two hosts on one machine (network namespaces): root only; skipped (77) without it.
add_test(NAME two_hosts_test COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/two_hosts.sh" "${NUNO_BINARY_BIN_DIR}"
         "${CMAKE_SOURCE_DIR}/deploy")
set_tests_properties(two_hosts_test PROPERTIES LABELS "service;interop" SKIP_RETURN_CODE 77 TIMEOUT 600)
