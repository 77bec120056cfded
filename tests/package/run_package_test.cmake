# ctest driver (cmake -P): install the cats build tree into a fresh prefix, check the installed
# files, then configure, build and run the consumer project against that prefix.
# Inputs: CATS_BUILD_DIR, CATS_SOURCE_DIR, WORK_DIR, CXX_COMPILER, BUILD_TYPE, LIBDIR, INCLUDEDIR, DATADIR.
foreach(var CATS_BUILD_DIR CATS_SOURCE_DIR WORK_DIR CXX_COMPILER BUILD_TYPE LIBDIR INCLUDEDIR DATADIR)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "run_package_test.cmake: ${var} not set")
  endif()
endforeach()

set(prefix "${WORK_DIR}/prefix")
set(consumer_build "${WORK_DIR}/consumer")
file(REMOVE_RECURSE "${WORK_DIR}")

execute_process(COMMAND "${CMAKE_COMMAND}" --install "${CATS_BUILD_DIR}" --config "${BUILD_TYPE}" --prefix "${prefix}"
                OUTPUT_QUIET COMMAND_ERROR_IS_FATAL ANY)

set(missing "")
foreach(file
    "${INCLUDEDIR}/cats/run.hpp"
    "${INCLUDEDIR}/cats/plant/reduced.hpp"
    "${INCLUDEDIR}/cats/control/dobapc.hpp"
    "${LIBDIR}/cmake/cats/catsConfig.cmake"
    "${LIBDIR}/cmake/cats/catsConfigVersion.cmake"
    "${LIBDIR}/cmake/cats/catsTargets.cmake"
    "${DATADIR}/cats/scenarios/paper.toml")
  if(NOT EXISTS "${prefix}/${file}")
    list(APPEND missing "${file}")
  endif()
endforeach()
file(GLOB libs "${prefix}/${LIBDIR}/libcats.*")
if(NOT libs)
  list(APPEND missing "${LIBDIR}/libcats.*")
endif()
if(missing)
  message(FATAL_ERROR "not installed under ${prefix}: ${missing}")
endif()

execute_process(COMMAND "${CMAKE_COMMAND}" -S "${CATS_SOURCE_DIR}/tests/package" -B "${consumer_build}"
                        "-DCMAKE_PREFIX_PATH=${prefix}" "-DCATS_EXPECTED_PREFIX=${prefix}"
                        "-DCMAKE_CXX_COMPILER=${CXX_COMPILER}" "-DCMAKE_BUILD_TYPE=${BUILD_TYPE}"
                        -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF
                COMMAND_ERROR_IS_FATAL ANY)
execute_process(COMMAND "${CMAKE_COMMAND}" --build "${consumer_build}" COMMAND_ERROR_IS_FATAL ANY)
execute_process(COMMAND "${consumer_build}/consumer" "${prefix}/${DATADIR}/cats/scenarios/paper.toml"
                COMMAND_ERROR_IS_FATAL ANY)
