# cats_embedded: PID, dobapc and ADRC in their sampled forms, C99, no heap, no I/O, freestanding
# (docs/embedded.md). cats links it: its sampled mode calls these laws.
add_library(cats_embedded STATIC src/pid.c src/dobapc.c src/adrc.c)
add_library(cats::embedded ALIAS cats_embedded)
target_include_directories(cats_embedded PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(cats_embedded PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF
                      POSITION_INDEPENDENT_CODE ON)
# The laws use the compiler's math builtins and no errno; -ffreestanding keeps the hosted
# library out of reach here too, as on a target.
target_compile_options(cats_embedded PRIVATE -ffreestanding -fno-math-errno)
cats_warnings(cats_embedded)

# `cats export c` writes these files into its folder: the command carries them, as raw string
# literals in a generated source (regenerated when one of them changes).
set(CATS_EMBEDDED_FILES
  include/cats_embedded/cats_embedded.h include/cats_embedded/cats_embedded_api.inc
  src/common.inc src/common_end.inc src/pid.c src/pid.inc src/dobapc.c src/dobapc.inc src/adrc.c src/adrc.inc)
include(${PROJECT_SOURCE_DIR}/cmake/text_table.cmake)
set(entries "")
foreach(f ${CATS_EMBEDDED_FILES})
  cats_raw_string(literal ${CMAKE_CURRENT_SOURCE_DIR}/${f} cats_embedded)
  string(APPEND entries "    {\"${f}\", ${literal}},\n")
endforeach()
cats_text_table(${CMAKE_CURRENT_BINARY_DIR}/embedded_sources.cpp embedded_sources.hpp cats::cli EmbeddedSource
                embedded_sources "${entries}")
set(CATS_EMBEDDED_SOURCES_CPP ${CMAKE_CURRENT_BINARY_DIR}/embedded_sources.cpp PARENT_SCOPE)
