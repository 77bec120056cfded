find_package(GTest REQUIRED)
include(GoogleTest)

# Every tests/test_*.cpp is one test program; gtest_discover_tests registers each TEST with ctest.
file(GLOB CATS_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${CATS_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  if(name STREQUAL "test_fmu" AND NOT TARGET cats_fmu)
    continue()  # it exports FMUs with the cats command (CATS_BUILD_APP)
  endif()
  if(name STREQUAL "test_serve" AND NOT TARGET cats_serve)
    continue()  # it starts cats serve (CATS_BUILD_APP, uPlot installed)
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
  if(name STREQUAL "test_export_c")
    target_link_libraries(${name} PRIVATE ${CMAKE_DL_LIBS})  # dlopen of the exported controller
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
  if(name STREQUAL "test_serve")
    # An HTTP client (cpp-httplib) speaking to the real cats serve, which runs cats-serve.
    target_link_libraries(${name} PRIVATE PkgConfig::CPPHTTPLIB nlohmann_json::nlohmann_json)
    add_dependencies(${name} cats_serve)
  endif()
  if(name STREQUAL "test_formats")
    # Reads the files back with matio and libhdf5: the static ones cats carries when self-contained.
    if(CATS_SELF_CONTAINED)
      target_include_directories(${name} SYSTEM PRIVATE ${MATIO_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
    else()
      target_link_libraries(${name} PRIVATE PkgConfig::MATIO PkgConfig::HDF5)
    endif()
  endif()
  if(name STREQUAL "test_stream")
    target_link_libraries(${name} PRIVATE fmt::fmt)  # fmt's runtime "{}" as the reference text
  endif()
  cats_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endforeach()

# --format mat and h5 read by scipy.io.loadmat and h5py against the CSV of the same run, and a
# 10^6-row MAT file written in bounded memory (docs/formats.md; about 3 s). The memory check
# (--long) is left out of the sanitizer build, whose shadow memory and quarantine are no measure.
if(TARGET cats_cli)
  if(CATS_SANITIZE)
    set(CATS_FORMATS_LONG)
  else()
    set(CATS_FORMATS_LONG --long 1000)
  endif()
  add_test(NAME formats_python
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/formats/check_formats.py $<TARGET_FILE:cats_cli>
            ${PROJECT_SOURCE_DIR}/scenarios ${CMAKE_CURRENT_BINARY_DIR}/formats_work ${CATS_FORMATS_LONG})
  set_tests_properties(formats_python PROPERTIES TIMEOUT 600)
endif()

# cats_embedded builds freestanding (no hosted library, C99 and C++ with -fno-exceptions
# -fno-rtti) for x86-64, and for Cortex-M4F/R5 when Debian's gcc-arm-none-eabi is installed
# (skipped, exit 77, when it is not).
add_test(NAME embedded_freestanding_x86_64
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/embedded/freestanding.sh ${PROJECT_SOURCE_DIR}/embedded
          ${CMAKE_C_COMPILER} ${CMAKE_CXX_COMPILER})
add_test(NAME embedded_freestanding_arm
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/embedded/freestanding.sh ${PROJECT_SOURCE_DIR}/embedded
          ${CMAKE_C_COMPILER} ${CMAKE_CXX_COMPILER} arm)
set_tests_properties(embedded_freestanding_arm PROPERTIES SKIP_RETURN_CODE 77)

# A real single-node Slurm (munged, slurmctld, slurmd of Debian's munge and slurm-wlm, configured in
# a temporary folder) runs scripts/slurm-sweep.sh: a 4-shard sweep and its merge, a cancelled shard
# that the merge names, its rerun (docs/slurm.md). Skipped (77) without the binaries. Not in the
# sanitize build: it drives the same cats sweep and merge as test_shard, which runs there, and
# would only add its ~15 s of daemons and scheduling.
if(TARGET cats_cli AND NOT CATS_SANITIZE)
  add_test(NAME slurm_sweep COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/test_slurm_sweep.sh
                                    $<TARGET_FILE:cats_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(slurm_sweep PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()

# The page of cats serve in Debian's chromium, driven by playwright-core from web/node_modules
# (tests/browser/serve_page.mjs; skipped, exit 77, without chromium, node or playwright-core).
# Not in the sanitize build: it adds a browser's start (~5 s) and checks the page, which the
# release build's server serves the same; the server's own code is covered there by test_serve.
find_program(CATS_NODE node)
if(TARGET cats_serve AND NOT CATS_SANITIZE)
  if(CATS_NODE)
    add_test(NAME serve_browser
      COMMAND ${CATS_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/serve_page.mjs $<TARGET_FILE:cats_cli>
              ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/serve.png)
  else()
    add_test(NAME serve_browser COMMAND ${CMAKE_COMMAND} -E echo "SKIP: node is missing")
    set_tests_properties(serve_browser PROPERTIES DISABLED TRUE)
  endif()
  set_tests_properties(serve_browser PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS browser)
endif()
