cmake_minimum_required(VERSION 3.25)
project(cats VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Cutterhead anti-torque system: plant models, controllers, scenarios")

option(CATS_BUILD_TESTS "Build the GoogleTest suite" ON)
option(CATS_BUILD_BENCHMARKS "Build the Google Benchmark targets" ON)
option(CATS_BUILD_EXAMPLES "Build the numbered examples" ON)
option(CATS_BUILD_APP "Build the cats command-line tool" ON)
option(CATS_SANITIZE "Build with AddressSanitizer and UBSan (any UB report aborts)" OFF)
option(CATS_WERROR "Treat warnings as errors on cats' own targets" OFF)
# The Python module (python/, pybind11). Not with CATS_SANITIZE: an ASan-instrumented extension
# loaded by an uninstrumented python3 needs the ASan runtime preloaded (LD_PRELOAD) into the
# interpreter, and LeakSanitizer then reports the interpreter's own allocations; the C++ code the
# module calls is the library the sanitized tests already cover.
option(CATS_BUILD_PYTHON "Build the Python module cats (pybind11; python/)" OFF)
option(CATS_BUILD_FUZZ "Build the libFuzzer target for the scenario loader (clang, CATS_SANITIZE)" OFF)
if(CATS_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "CATS_BUILD_FUZZ needs clang (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  if(NOT CATS_SANITIZE)
    message(FATAL_ERROR "CATS_BUILD_FUZZ needs CATS_SANITIZE=ON: the fuzzer runs under ASan and UBSan")
  endif()
endif()

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(SUNDIALS 6 REQUIRED CONFIG)  # Debian libsundials-dev: CVODE for stiff plants (the rig)
find_package(PkgConfig REQUIRED)
pkg_check_modules(NLOPT REQUIRED IMPORTED_TARGET nlopt)  # Debian libnlopt-cxx-dev (nlopt.hpp): cats tune
# --format mat and h5 (docs/formats.md): Debian libmatio-dev and libhdf5-dev (its serial build).
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
pkg_check_modules(HDF5 REQUIRED IMPORTED_TARGET hdf5-serial)

function(cats_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                         -Wno-sign-conversion)
  if(CATS_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(CATS_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-sanitize-recover=all
                           -fno-omit-frame-pointer)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined -fno-sanitize-recover=all)
  endif()
endfunction()

# The embedded controller library (C99, freestanding; docs/embedded.md): the sampled laws that
# cats' simulator and an exported controller both run.
add_subdirectory(embedded)

file(GLOB_RECURSE CATS_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/*.cpp)
add_library(cats ${CATS_SOURCES})
add_library(cats::cats ALIAS cats)
target_compile_features(cats PUBLIC cxx_std_20)
target_include_directories(cats PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Start-up of the cats command (issue 10): on this machine each shared C++ library costs a
# process about 1-2.5 ms to map and relocate (libstdc++ alone 2.7 ms, bench/results.md). With
# CATS_SELF_CONTAINED, fmt and toml++ are compiled in (their header-only modes) and SUNDIALS,
# libstdc++ and libgcc are linked statically, so that the command needs only libc and libm, and
# libnlopt (a C library; Debian ships no static one).
if(CATS_SANITIZE)
  set(CATS_SELF_CONTAINED_DEFAULT OFF)
else()
  set(CATS_SELF_CONTAINED_DEFAULT ON)
endif()
option(CATS_SELF_CONTAINED "fmt, toml++ compiled in; SUNDIALS, libstdc++ static in the cats command"
       ${CATS_SELF_CONTAINED_DEFAULT})
if(CATS_SELF_CONTAINED)
  set(CATS_FMT fmt::fmt-header-only)
  set(CATS_SUNDIALS_KIND static)
else()
  set(CATS_FMT fmt::fmt)
  set(CATS_SUNDIALS_KIND shared)
endif()
target_link_libraries(cats
  PUBLIC Eigen3::Eigen Boost::headers cats::embedded
  PRIVATE ${CATS_FMT} nlohmann_json::nlohmann_json Threads::Threads PkgConfig::NLOPT
          SUNDIALS::cvode_${CATS_SUNDIALS_KIND} SUNDIALS::nvecserial_${CATS_SUNDIALS_KIND}
          SUNDIALS::sunlinsoldense_${CATS_SUNDIALS_KIND} SUNDIALS::sunmatrixdense_${CATS_SUNDIALS_KIND})
if(CATS_SELF_CONTAINED)
  # matio and HDF5 (--format mat, h5) linked statically into the executables, with szip and zlib: Debian's shared libhdf5
  # loads libcurl, OpenSSL, Kerberos and 30 more libraries, which took `cats --version` from 1.2 to
  # 5.6 ms (docs/formats.md); the static archive's objects need none of them.
  find_library(CATS_MATIO_STATIC NAMES libmatio.a REQUIRED)
  find_library(CATS_HDF5_STATIC NAMES libhdf5.a PATHS ${HDF5_LIBRARY_DIRS} NO_DEFAULT_PATH REQUIRED)
  find_library(CATS_SZ_STATIC NAMES libsz.a REQUIRED)
  find_library(CATS_AEC_STATIC NAMES libaec.a REQUIRED)
  find_library(CATS_Z_STATIC NAMES libz.a REQUIRED)
  # Into executables only: Debian's libmatio.a is not position-independent (mat73.o), so a shared
  # object that links cats (the Python module) takes the shared libraries.
  target_include_directories(cats SYSTEM PRIVATE ${MATIO_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
  set(CATS_IS_EXE "$<STREQUAL:$<TARGET_PROPERTY:TYPE>,EXECUTABLE>")
  foreach(lib ${CATS_MATIO_STATIC} ${CATS_HDF5_STATIC} ${CATS_SZ_STATIC} ${CATS_AEC_STATIC} ${CATS_Z_STATIC})
    target_link_libraries(cats PRIVATE "$<${CATS_IS_EXE}:${lib}>")
  endforeach()
  target_link_libraries(cats PRIVATE ${CMAKE_DL_LIBS} "$<$<NOT:${CATS_IS_EXE}>:PkgConfig::MATIO>"
                        "$<$<NOT:${CATS_IS_EXE}>:PkgConfig::HDF5>")
else()
  target_link_libraries(cats PRIVATE PkgConfig::MATIO PkgConfig::HDF5)
endif()
if(CATS_SANITIZE OR CATS_SELF_CONTAINED)
  # Debian's toml++ is a shared library built without sanitizers: compile the parser into cats
  # (its header-only mode) so that ASan, UBSan and the fuzzer's coverage see it too, and so that
  # the self-contained command does not load it.
  get_target_property(CATS_TOML_INCLUDE tomlplusplus::tomlplusplus INTERFACE_INCLUDE_DIRECTORIES)
  target_include_directories(cats SYSTEM PRIVATE ${CATS_TOML_INCLUDE})
  # and with its own assertions off (src/scenario/toml.hpp says why).
  target_compile_definitions(cats PRIVATE TOML_HEADER_ONLY=1 CATS_TOML_ASSERTS_OFF=1)
else()
  target_link_libraries(cats PRIVATE tomlplusplus::tomlplusplus)
endif()
set_target_properties(cats PROPERTIES POSITION_INDEPENDENT_CODE ON)
set_property(SOURCE ${PROJECT_SOURCE_DIR}/src/fmu/fmu.cpp APPEND PROPERTY COMPILE_DEFINITIONS
             "CATS_VERSION_TEXT=\"${PROJECT_VERSION}\"")
cats_warnings(cats)
if(CATS_BUILD_FUZZ)
  # Coverage feedback for libFuzzer from the loader only (with toml++ compiled in), not from the
  # simulation's hot loops, which the tests in this build run too.
  file(GLOB_RECURSE CATS_LOADER_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/scenario/*.cpp
       ${PROJECT_SOURCE_DIR}/src/plant/*_section.cpp)
  set_source_files_properties(${CATS_LOADER_SOURCES} ${PROJECT_SOURCE_DIR}/src/signal.cpp
                              PROPERTIES COMPILE_OPTIONS -fsanitize=fuzzer-no-link)
endif()

if(CATS_BUILD_APP)
  find_package(CLI11 REQUIRED)
  file(GLOB CATS_APP_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/app/*.cpp)
  add_executable(cats_cli ${CATS_APP_SOURCES} ${CATS_EMBEDDED_SOURCES_CPP})
  target_include_directories(cats_cli PRIVATE ${PROJECT_SOURCE_DIR}/app)
  set_target_properties(cats_cli PROPERTIES OUTPUT_NAME cats)
  target_link_libraries(cats_cli PRIVATE cats::cats CLI11::CLI11 ${CATS_FMT} nlohmann_json::nlohmann_json)
  if(CATS_SELF_CONTAINED)
    target_link_options(cats_cli PRIVATE -static-libstdc++ -static-libgcc)
  endif()
  cats_warnings(cats_cli)
  install(TARGETS cats_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  # cats export fmu writes the zip with Debian's minizip (libminizip-dev); self-contained, its
  # static library and zlib's are linked in, so that the command still needs only libc and libm.
  if(CATS_SELF_CONTAINED)
    find_library(CATS_MINIZIP_STATIC NAMES libminizip.a REQUIRED)
    find_library(CATS_ZLIB_STATIC NAMES libz.a REQUIRED)
    find_path(CATS_MINIZIP_INCLUDE zip.h PATH_SUFFIXES minizip REQUIRED)
    target_include_directories(cats_cli SYSTEM PRIVATE ${CATS_MINIZIP_INCLUDE})
    target_link_libraries(cats_cli PRIVATE ${CATS_MINIZIP_STATIC} ${CATS_ZLIB_STATIC})
  else()
    pkg_check_modules(MINIZIP REQUIRED IMPORTED_TARGET minizip)
    target_link_libraries(cats_cli PRIVATE PkgConfig::MINIZIP)
  endif()
  # cats shadow and cats plc-sim speak Modbus TCP with Debian's libmodbus (libmodbus-dev), opened with
  # dlopen when one of them runs (app/modbus.cpp): its header here, no link.
  pkg_check_modules(MODBUS REQUIRED libmodbus)
  target_include_directories(cats_cli SYSTEM PRIVATE ${MODBUS_INCLUDE_DIRS})
  target_link_libraries(cats_cli PRIVATE ${CMAKE_DL_LIBS})
  target_compile_definitions(cats_cli PRIVATE "CATS_INSTALL_LIBDIR=\"${CMAKE_INSTALL_LIBDIR}\""
                             "CATS_VERSION_TEXT=\"${PROJECT_VERSION}\"")
  # The FMU binary `cats export fmu` embeds, beside the cats executable.
  add_subdirectory(fmu)
  add_dependencies(cats_cli cats_fmu)
  # cats-serve, which `cats serve` runs (docs/serve.md): Debian's cpp-httplib, kept out of the cats
  # command (it brings OpenSSL, zlib and brotli with it), and the page of web/ compiled in.
  pkg_check_modules(CPPHTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
  include(cmake/web_assets.cmake)
  if(CATS_WEB_ASSETS_CPP)
    add_executable(cats_serve app/serve/main.cpp app/serve/server.cpp app/serve/pool.cpp ${CATS_WEB_ASSETS_CPP})
    target_include_directories(cats_serve PRIVATE ${PROJECT_SOURCE_DIR}/app)
    set_target_properties(cats_serve PROPERTIES OUTPUT_NAME cats-serve)
    target_link_libraries(cats_serve PRIVATE cats::cats CLI11::CLI11 ${CATS_FMT} nlohmann_json::nlohmann_json
                          PkgConfig::CPPHTTPLIB Threads::Threads)
    cats_warnings(cats_serve)
    add_dependencies(cats_cli cats_serve)
    install(TARGETS cats_serve RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endif()

if(CATS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(CATS_BUILD_PYTHON AND CATS_SANITIZE)
  message(STATUS "cats: CATS_BUILD_PYTHON is ignored with CATS_SANITIZE (see the option)")
elseif(CATS_BUILD_PYTHON)
  if(NOT CATS_BUILD_APP)
    message(FATAL_ERROR "CATS_BUILD_PYTHON needs CATS_BUILD_APP: its tests compare with the command's files")
  endif()
  add_subdirectory(python)
endif()
if(CATS_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(CATS_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(CATS_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

install(TARGETS cats cats_embedded EXPORT catsTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/cats DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY embedded/include/cats_embedded DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT catsTargets NAMESPACE cats:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cats)
configure_package_config_file(cmake/catsConfig.cmake.in
  ${PROJECT_BINARY_DIR}/catsConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cats)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/catsConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${PROJECT_BINARY_DIR}/catsConfig.cmake ${PROJECT_BINARY_DIR}/catsConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cats)
install(DIRECTORY scenarios DESTINATION ${CMAKE_INSTALL_DATADIR}/cats)

# The install tree works for a project outside ours: install into a fresh prefix under the
# build tree, then configure, build and run tests/package against it with find_package(cats).
# (Not with CATS_SANITIZE: the consumer would need the sanitizer runtimes too.)
if(CATS_BUILD_TESTS AND NOT CATS_SANITIZE)
  add_test(NAME package_find_package
    COMMAND ${CMAKE_COMMAND}
      -DCATS_BUILD_DIR=${PROJECT_BINARY_DIR}
      -DCATS_SOURCE_DIR=${PROJECT_SOURCE_DIR}
      -DWORK_DIR=${PROJECT_BINARY_DIR}/package_test
      -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
      -DBUILD_TYPE=$<CONFIG>
      -DLIBDIR=${CMAKE_INSTALL_LIBDIR}
      -DINCLUDEDIR=${CMAKE_INSTALL_INCLUDEDIR}
      -DDATADIR=${CMAKE_INSTALL_DATADIR}
      -P ${PROJECT_SOURCE_DIR}/tests/package/run_package_test.cmake)
  set_tests_properties(package_find_package PROPERTIES TIMEOUT 600 LABELS package)
endif()
