add_subdirectory(common)
add_subdirectory(hal)
add_subdirectory(perception)
add_subdirectory(skills)
