# The FMU binary (docs/fmu.md): cats' controllers, plants and integrators behind the FMI 2.0
# co-simulation functions, as one shared object that `cats export fmu` puts into every FMU as
# binaries/linux64/<modelIdentifier>.so. Self-contained (the release build), libstdc++, libgcc,
# SUNDIALS (Debian's static libraries are PIC), fmt and toml++ are inside, so that it needs only
# libc, libm and the loader; it exports the fmi2* functions and nothing else.
add_library(cats_fmu MODULE cats_fmu.cpp)
target_link_libraries(cats_fmu PRIVATE cats::cats ${CATS_FMT})
set_target_properties(cats_fmu PROPERTIES
  PREFIX ""
  OUTPUT_NAME cats_fmu
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}
  LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/exports.map)
target_link_options(cats_fmu PRIVATE -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/exports.map -Wl,-Bsymbolic
                    -Wl,--as-needed)
if(CATS_SELF_CONTAINED)
  target_link_options(cats_fmu PRIVATE -static-libstdc++ -static-libgcc -Wl,--no-undefined)
endif()
cats_warnings(cats_fmu)
install(TARGETS cats_fmu LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/cats)
