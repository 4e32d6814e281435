# Run after fastddsgen on the generated sources (GENERATED: a list; only the <idl>.cxx files
# hold such calls). With -typeobject, fastddsgen 2.x
# makes every struct's default constructor call register<idl>Types(), which looks up and
# re-adds every TypeObject of the file in Fast DDS's global TypeObjectFactory (string-keyed
# maps, memcmp of identifiers). Messages are built each tick (sequence resizes construct
# elements), so in a 1 kHz walk this cost about a quarter of the process's time. The
# TypeObjects are needed only by the dynamic-type printer (`foothold echo`), which registers
# them once (foothold::runtime::register_type_objects), so the calls are removed here.
foreach(file IN LISTS GENERATED)
  file(READ "${file}" text)
  string(REGEX REPLACE "\n[ \t]*// Just to register all known types\n[ \t]*register[A-Za-z0-9_]*Types\\(\\);"
         "" stripped "${text}")
  string(REGEX MATCH "\n[ \t]*register[A-Za-z0-9_]*Types\\(\\);" left "${stripped}")
  if(left AND NOT file MATCHES "TypeObject\\.cxx$")
    message(FATAL_ERROR "${file}: a type-registration call of an unknown form is left: ${left}")
  endif()
  if(NOT stripped STREQUAL text)
    file(WRITE "${file}" "${stripped}")
  endif()
endforeach()
