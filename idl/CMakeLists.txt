# The DDS contract: ROS 2's own message layouts (ros2/) and nuno's (nuno_msgs/), generated
# by fastddsgen at build time with ROS 2 type names (-typeros2) and without -typeobject:
# with type objects Cyclone DDS refuses the match while Fast DDS still reports one.
find_program(FASTDDSGEN fastddsgen REQUIRED)

file(GLOB_RECURSE NUNO_IDL_FILES CONFIGURE_DEPENDS
  "${CMAKE_CURRENT_SOURCE_DIR}/ros2/*.idl" "${CMAKE_CURRENT_SOURCE_DIR}/nuno_msgs/*.idl")
set(NUNO_IDL_GEN_DIR "${CMAKE_CURRENT_BINARY_DIR}/gen")

set(generated_sources)
foreach(idl ${NUNO_IDL_FILES})
  file(RELATIVE_PATH rel "${CMAKE_CURRENT_SOURCE_DIR}" "${idl}")
  string(REGEX REPLACE "^ros2/" "" rel "${rel}")
  get_filename_component(pkg_dir "${rel}" DIRECTORY)   # e.g. sensor_msgs/msg
  get_filename_component(name "${rel}" NAME_WE)        # e.g. JointState
  set(out_dir "${NUNO_IDL_GEN_DIR}/${pkg_dir}")
  set(tmp_dir "${CMAKE_CURRENT_BINARY_DIR}/tmp/${pkg_dir}/${name}")
  set(outputs "${out_dir}/${name}.h" "${out_dir}/${name}.cxx"
              "${out_dir}/${name}PubSubTypes.h" "${out_dir}/${name}PubSubTypes.cxx")
  # fastddsgen also writes every included type into its output folder, and needs that
  # folder to exist: run it in a private folder and keep only this file's own outputs.
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND ${CMAKE_COMMAND} -E make_directory "${tmp_dir}" "${out_dir}"
    COMMAND ${FASTDDSGEN} -typeros2 -replace -cs
            -I "${CMAKE_CURRENT_SOURCE_DIR}/ros2" -I "${CMAKE_CURRENT_SOURCE_DIR}"
            -d "${tmp_dir}" "${idl}"
    COMMAND ${CMAKE_COMMAND} -E copy_if_different
            "${tmp_dir}/${name}.h" "${tmp_dir}/${name}.cxx"
            "${tmp_dir}/${name}PubSubTypes.h" "${tmp_dir}/${name}PubSubTypes.cxx" "${out_dir}"
    DEPENDS "${idl}"
    COMMENT "fastddsgen ${rel}"
    VERBATIM)
  list(APPEND generated_sources "${out_dir}/${name}.cxx" "${out_dir}/${name}PubSubTypes.cxx")
endforeach()

add_library(nuno_idl SHARED ${generated_sources})
target_include_directories(nuno_idl PUBLIC "${NUNO_IDL_GEN_DIR}")
target_link_libraries(nuno_idl PUBLIC fastrtps fastcdr)
target_compile_options(nuno_idl PRIVATE -w)  # generated code
