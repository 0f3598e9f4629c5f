# Unit tests of the learner (CI-sized: seconds each, seeded, CPU).
add_executable(nuno_learner_tests
  environment_test.cpp
  reward_test.cpp
  tabular_edpn_test.cpp
  discriminators_test.cpp
  generators_test.cpp
  grad_cam_test.cpp
  demonstrations_test.cpp
  files_test.cpp
  ga_gail_test.cpp
  kernels_test.cpp)
# kernels_test.cpp checks private loops against torch's own ops: the one test that includes torch.
target_include_directories(nuno_learner_tests PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/../src")
target_link_libraries(nuno_learner_tests PRIVATE nuno_learner torch GTest::gtest_main)
include(GoogleTest)
gtest_discover_tests(nuno_learner_tests DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1")

# The dataset library has no torch: its tests build and run in seconds.
add_executable(nuno_dataset_tests dataset_test.cpp)
target_link_libraries(nuno_dataset_tests PRIVATE nuno_dataset opencv_core GTest::gtest_main)
gtest_discover_tests(nuno_dataset_tests DISCOVERY_TIMEOUT 60)
