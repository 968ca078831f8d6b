# DDS types: fastddsgen generates C++ from ecoflight.idl at build time into the build tree.
# Generated code is never committed.
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_program(FASTDDSGEN fastddsgen REQUIRED)

set(ECOFLIGHT_IDL ${CMAKE_CURRENT_SOURCE_DIR}/ecoflight.idl)
set(ECOFLIGHT_IDL_OUT ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(ECOFLIGHT_IDL_SOURCES
  ${ECOFLIGHT_IDL_OUT}/ecoflight.cxx
  ${ECOFLIGHT_IDL_OUT}/ecoflightPubSubTypes.cxx
  ${ECOFLIGHT_IDL_OUT}/ecoflightTypeObject.cxx)
set(ECOFLIGHT_IDL_HEADERS
  ${ECOFLIGHT_IDL_OUT}/ecoflight.h
  ${ECOFLIGHT_IDL_OUT}/ecoflightPubSubTypes.h
  ${ECOFLIGHT_IDL_OUT}/ecoflightTypeObject.h)

add_custom_command(
  OUTPUT ${ECOFLIGHT_IDL_SOURCES} ${ECOFLIGHT_IDL_HEADERS}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${ECOFLIGHT_IDL_OUT}
  COMMAND ${FASTDDSGEN} -replace -typeobject -d ${ECOFLIGHT_IDL_OUT} ${ECOFLIGHT_IDL}
  # The type registration once per type instead of in every sample's constructor (the script says why).
  COMMAND ${CMAKE_COMMAND} -DFILE=${ECOFLIGHT_IDL_OUT}/ecoflight.cxx -P ${CMAKE_CURRENT_SOURCE_DIR}/register_once.cmake
  DEPENDS ${ECOFLIGHT_IDL} ${CMAKE_CURRENT_SOURCE_DIR}/register_once.cmake
  COMMENT "fastddsgen: generating DDS types from ecoflight.idl"
  VERBATIM)

add_library(ecoflight_idl STATIC ${ECOFLIGHT_IDL_SOURCES} ${ECOFLIGHT_IDL_HEADERS})
add_library(ecoflight::idl ALIAS ecoflight_idl)
# Generated code: include as <ecoflight.h>, <ecoflightPubSubTypes.h>; not held to our warning flags.
target_include_directories(ecoflight_idl SYSTEM PUBLIC ${ECOFLIGHT_IDL_OUT})
target_link_libraries(ecoflight_idl PUBLIC fastrtps fastcdr)
set_target_properties(ecoflight_idl PROPERTIES POSITION_INDEPENDENT_CODE ON)
# UBSan: fastcdr 1.0's Cdr.h serialises a sequence of arrays as serializeArray(v.data(), n), which
# calls data() on the first array through that pointer: null for an empty sequence (a trajectory
# reply that carries an error has no states). That member call on a null pointer is UB in the
# header, instantiated here, and aborts a -fno-sanitize-recover build. The generated code alone
# goes without the null check; ours keeps every check (docs/reliability.md, "Sanitizers").
if(ECOFLIGHT_SANITIZE MATCHES "undefined")
  target_compile_options(ecoflight_idl PRIVATE -fno-sanitize=null)
endif()
# The IDL itself, installed next to the binaries' docs for other DDS vendors' tools (Cyclone idlc).
set(ECOFLIGHT_IDL_FILE ${ECOFLIGHT_IDL} CACHE INTERNAL "ecoflight.idl path")

# Field-level reflection of the same types (JSON, CSV, JSON Schema, a registry by DDS type name)
# for the subscriber tools and the Foxglove bridge: idl/gen_reflect.py, at build time, from the IDL.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(ECOFLIGHT_REFLECT_OUT ${ECOFLIGHT_IDL_OUT}/ecoflight_reflect.h ${ECOFLIGHT_IDL_OUT}/ecoflight_reflect.cpp)
add_custom_command(
  OUTPUT ${ECOFLIGHT_REFLECT_OUT}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${ECOFLIGHT_IDL_OUT}
  COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/gen_reflect.py ${ECOFLIGHT_IDL} ${ECOFLIGHT_REFLECT_OUT}
  DEPENDS ${ECOFLIGHT_IDL} ${CMAKE_CURRENT_SOURCE_DIR}/gen_reflect.py
  COMMENT "gen_reflect.py: generating JSON/CSV reflection from ecoflight.idl"
  VERBATIM)
add_library(ecoflight_reflect STATIC ${ECOFLIGHT_REFLECT_OUT})
add_library(ecoflight::reflect ALIAS ecoflight_reflect)
target_link_libraries(ecoflight_reflect PUBLIC ecoflight_idl PRIVATE fmt::fmt)
set_target_properties(ecoflight_reflect PROPERTIES POSITION_INDEPENDENT_CODE ON)
