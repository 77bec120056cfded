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
