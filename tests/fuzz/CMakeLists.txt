# Fuzzing the validators and the config parsers with libFuzzer. The fuzzers need clang:
# run_fuzzers.sh configures a second build with clang and -DNUNO_FUZZ=ON and runs them from
# the checked-in corpus (ctest's fuzz_smoke does that for 20 s each).

# nuno_fuzz_corpus DIR writes the message fuzzer's seeds (checked in under corpus/messages/).
add_executable(nuno_fuzz_corpus make_corpus.cpp)
target_link_libraries(nuno_fuzz_corpus PRIVATE nuno_idl)

if(NUNO_FUZZ)
  add_executable(fuzz_messages fuzz_messages.cpp)
  target_link_libraries(fuzz_messages PRIVATE nuno_common nuno_hal)
  target_compile_definitions(fuzz_messages PRIVATE NUNO_URDF_PATH="${CMAKE_SOURCE_DIR}/deploy/urdf/nextage.urdf")
  add_executable(fuzz_config fuzz_config.cpp)
  target_link_libraries(fuzz_config PRIVATE nuno_common nuno_supervisor)
  foreach(fuzzer fuzz_messages fuzz_config)
    target_link_options(${fuzzer} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()

add_test(NAME fuzz_smoke COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzers.sh" "${CMAKE_SOURCE_DIR}" 20)
set_tests_properties(fuzz_smoke PROPERTIES LABELS "fuzz" TIMEOUT 1200
                     ENVIRONMENT "NUNO_FUZZ_BUILD_DIR=${CMAKE_BINARY_DIR}-fuzz")
