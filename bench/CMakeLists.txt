find_package(benchmark REQUIRED)

# Micro-benchmarks of the hot loop and whole-scenario timings. Not a test: run it by hand,
#   build/bench/bench_cats [--benchmark_filter=...]
add_executable(bench_cats bench_cats.cpp)
target_link_libraries(bench_cats PRIVATE cats::cats benchmark::benchmark)
target_compile_definitions(bench_cats PRIVATE CATS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
cats_warnings(bench_cats)

# One scenario run timed in-process, as JSON (bench/vs-scipy and bench/targets.sh call it).
add_executable(cats_time cats_time.cpp)
target_link_libraries(cats_time PRIVATE cats::cats fmt::fmt)
cats_warnings(cats_time)

# The Python model of bench/vs-scipy must agree with cats (a 0.5 s run of both controllers at
# 1e-12, ~1 s): a test, where Debian's python3-scipy is installed; the benchmark itself is not.
if(CATS_BUILD_TESTS)
  execute_process(COMMAND /usr/bin/python3 -c "import scipy, numpy, tomllib"
                  RESULT_VARIABLE CATS_HAVE_SCIPY OUTPUT_QUIET ERROR_QUIET)
  if(CATS_HAVE_SCIPY EQUAL 0)
    add_test(NAME vs_scipy_models_agree
             COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/vs-scipy --check --quiet --duration-s 0.5
                     --cats-time $<TARGET_FILE:cats_time> --scenario ${PROJECT_SOURCE_DIR}/scenarios/paper.toml)
    set_tests_properties(vs_scipy_models_agree PROPERTIES TIMEOUT 60)
  else()
    message(STATUS "python3-scipy not found: no vs_scipy_models_agree test")
  endif()
endif()
