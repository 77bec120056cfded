# Numbered examples: short programs to read in order. CI builds and runs each one as a test;
# an example returns non-zero when its run fails.
file(GLOB CATS_EXAMPLE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/[0-9][0-9]_*.cpp)
foreach(src ${CATS_EXAMPLE_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE cats::cats)
  target_compile_definitions(${name} PRIVATE CATS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  cats_warnings(${name})
  if(CATS_BUILD_TESTS)
    add_test(NAME example_${name} COMMAND ${name})
    set_tests_properties(example_${name} PROPERTIES TIMEOUT 300 LABELS example)
  endif()
endforeach()
