# Micro-benchmark of the networks (not a test): training steps per second at batch 32 of
# the discriminators and the EDPN P-network, beside the same networks in PyTorch.
add_executable(nuno_learner_bench learner_bench.cpp)
target_link_libraries(nuno_learner_bench PRIVATE nuno_learner CLI11::CLI11)
target_compile_definitions(nuno_learner_bench PRIVATE
  NUNO_LEARNER_PYTORCH_BENCH="${CMAKE_CURRENT_SOURCE_DIR}/pytorch_bench.py")
