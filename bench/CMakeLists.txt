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
