cmake_minimum_required(VERSION 3.25)
project(nuno VERSION 0.1.0 LANGUAGES C CXX)

# nuno: robot middleware for learning cloth manipulation on a Kawada NEXTAGE.
# Module map and dependency rules: README.md and docs/architecture.md.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
include(GNUInstallDirs)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
# Debian's Simbody is built without NDEBUG; code compiled with it sees other class
# layouts and crashes. No target of ours defines NDEBUG, so asserts stay on everywhere.
string(REPLACE "-DNDEBUG" "" CMAKE_CXX_FLAGS_RELWITHDEBINFO "${CMAKE_CXX_FLAGS_RELWITHDEBINFO}")
string(REPLACE "-DNDEBUG" "" CMAKE_CXX_FLAGS_RELEASE "${CMAKE_CXX_FLAGS_RELEASE}")
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(urdfdom REQUIRED)
find_package(Simbody REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TINYXML2 REQUIRED IMPORTED_TARGET tinyxml2)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

# Where the running binaries find the robot description, configs and QoS profiles
# when started from the build tree (an installed tree uses its own paths).
set(NUNO_SOURCE_DEPLOY_DIR "${CMAKE_SOURCE_DIR}/deploy")
set(NUNO_BINARY_BIN_DIR "${CMAKE_BINARY_DIR}/bin")
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")

option(NUNO_NEXTAGE_ROS1 "build the nextage-ros1 driver of the real robot and its ROS 1 emulator (ROS 1 from Debian; deploy/bootstrap.sh installs it)" ON)
option(NUNO_FUZZ "also build the libFuzzer targets (clang only; tests/fuzz/run_fuzzers.sh does it)" OFF)

enable_testing()

add_subdirectory(idl)
add_subdirectory(hal)
add_subdirectory(learner)
add_subdirectory(sim)
add_subdirectory(services)
add_subdirectory(deploy)
add_subdirectory(cli)
add_subdirectory(tests)

# `cmake --install build [--prefix P]`: the binaries, the units, share/nuno and etc/nuno
# (deploy/CMakeLists.txt; docs/operations.md).
set_target_properties(nuno nuno-hal nuno-perception nuno-skills nuno-learner PROPERTIES
                      INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
install(TARGETS nuno nuno-hal nuno-perception nuno-skills nuno-learner nuno_idl
        RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}" LIBRARY DESTINATION "${CMAKE_INSTALL_LIBDIR}")
