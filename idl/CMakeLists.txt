# Topic types: generated from the IDL at build time by fastddsgen (never committed), built
# into one shared library that the runtime, every plugin and every tool link.
set(FOOTHOLD_IDL_FILES common robot contact walking hqp executor)
set(FOOTHOLD_IDL_FILES ${FOOTHOLD_IDL_FILES} PARENT_SCOPE)   # interfaces/ embeds their text
set(generated_dir ${CMAKE_BINARY_DIR}/generated/foothold_msgs)
file(MAKE_DIRECTORY ${generated_dir})

set(generated_sources)
set(generated_outputs)
set(idl_paths)
set(generate_commands)
foreach(idl IN LISTS FOOTHOLD_IDL_FILES)
  list(APPEND idl_paths ${CMAKE_CURRENT_SOURCE_DIR}/${idl}.idl)
  list(APPEND generated_outputs
    ${generated_dir}/${idl}.h ${generated_dir}/${idl}.cxx
    ${generated_dir}/${idl}PubSubTypes.h ${generated_dir}/${idl}PubSubTypes.cxx
    ${generated_dir}/${idl}TypeObject.h ${generated_dir}/${idl}TypeObject.cxx)
  list(APPEND generated_sources
    ${generated_dir}/${idl}.cxx ${generated_dir}/${idl}PubSubTypes.cxx
    ${generated_dir}/${idl}TypeObject.cxx)
  list(APPEND generate_commands
    COMMAND ${FASTDDSGEN} -typeobject -replace -I ${CMAKE_CURRENT_SOURCE_DIR}
            -d ${generated_dir} ${CMAKE_CURRENT_SOURCE_DIR}/${idl}.idl)
endforeach()
# One command for all the files: fastddsgen may rewrite an included IDL's files too, so the
# type-registration calls are stripped only once every file is generated.
add_custom_command(
  OUTPUT ${generated_outputs}
  ${generate_commands}
  COMMAND ${CMAKE_COMMAND} "-DGENERATED=${generated_sources}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/register_types_once.cmake
  DEPENDS ${idl_paths} ${CMAKE_CURRENT_SOURCE_DIR}/register_types_once.cmake
  COMMENT "fastddsgen ${FOOTHOLD_IDL_FILES}"
  VERBATIM)

add_library(foothold_msgs SHARED ${generated_sources})
add_library(foothold::msgs ALIAS foothold_msgs)
target_include_directories(foothold_msgs PUBLIC
  $<BUILD_INTERFACE:${CMAKE_BINARY_DIR}/generated>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(foothold_msgs PROPERTIES EXPORT_NAME msgs INSTALL_RPATH "$ORIGIN")
install(TARGETS foothold_msgs EXPORT footholdTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${generated_dir}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/foothold_msgs
  FILES_MATCHING PATTERN "*.h")
target_link_libraries(foothold_msgs PUBLIC fastrtps fastcdr)
# The generated code is not ours to warn about.
set_source_files_properties(${generated_sources} PROPERTIES COMPILE_OPTIONS "-w")
target_compile_options(foothold_msgs PRIVATE $<$<COMPILE_LANGUAGE:CXX>:${FOOTHOLD_WARNINGS}>)
