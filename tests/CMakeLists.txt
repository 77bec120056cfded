find_package(GTest REQUIRED)
include(GoogleTest)

# Every tests/test_*.cpp is one test program; gtest_discover_tests registers each TEST with ctest.
file(GLOB CATS_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${CATS_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  if(name STREQUAL "test_fmu" AND NOT TARGET cats_fmu)
    continue()  # it exports FMUs with the cats command (CATS_BUILD_APP)
  endif()
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE cats::cats GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE
    CATS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    CATS_CLI="$<IF:$<TARGET_EXISTS:cats_cli>,$<TARGET_FILE:cats_cli>,>")
  if(TARGET cats_cli)
    add_dependencies(${name} cats_cli)
  endif()
  if(name STREQUAL "test_plots")
    # The figure code of the CLI (pure functions: decimation, palette, units, quoting).
    target_sources(${name} PRIVATE ${PROJECT_SOURCE_DIR}/app/plots.cpp)
    target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/app)
    target_link_libraries(${name} PRIVATE fmt::fmt)
  endif()
  if(name STREQUAL "test_fmu")
    # The test-only FMU importer: Debian's minizip unzips, libxml2 reads modelDescription.xml,
    # dlopen loads the binary that `cats export fmu` embeds.
    find_package(LibXml2 REQUIRED)
    pkg_check_modules(TEST_MINIZIP REQUIRED IMPORTED_TARGET minizip)
    target_link_libraries(${name} PRIVATE LibXml2::LibXml2 PkgConfig::TEST_MINIZIP ${CMAKE_DL_LIBS})
    if(TARGET cats_fmu)
      add_dependencies(${name} cats_fmu)
    endif()
    if(CATS_SELF_CONTAINED)
      target_compile_definitions(${name} PRIVATE CATS_FMU_SELF_CONTAINED=1)
    endif()
  endif()
  if(name STREQUAL "test_stream")
    target_link_libraries(${name} PRIVATE fmt::fmt)  # fmt's runtime "{}" as the reference text
  endif()
  cats_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endforeach()
