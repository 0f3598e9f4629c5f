# Shared by every service and the CLI: DDS node and QoS profiles, config files, logging,
# signals, paths, readiness (sd_notify). Links the generated DDS contract.
add_library(nuno_common STATIC
  src/config.cpp
  src/dds.cpp
  src/diagnostics.cpp
  src/logging.cpp
  src/message_checks.cpp
  src/rejections.cpp
  src/paths.cpp
  src/service_main.cpp
  src/service_notify.cpp
  src/signals.cpp
  src/time.cpp)
target_include_directories(nuno_common PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(nuno_common PUBLIC nuno_idl nuno_hal fastrtps spdlog::spdlog Threads::Threads
                      PRIVATE CLI11::CLI11 PkgConfig::SYSTEMD)
target_compile_definitions(nuno_common PRIVATE NUNO_SOURCE_DEPLOY_DIR="${NUNO_SOURCE_DEPLOY_DIR}")
set_target_properties(nuno_common PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Unit tests: the message checks, the refused-message count, the config parser.
add_executable(nuno_common_tests tests/common_test.cpp)
target_link_libraries(nuno_common_tests PRIVATE nuno_common GTest::gtest_main)
include(GoogleTest)
gtest_discover_tests(nuno_common_tests DISCOVERY_TIMEOUT 30)
