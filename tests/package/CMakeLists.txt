# A project outside the cats tree that uses an installed cats, as a user would:
#   cmake -S tests/package -B build-consumer -DCMAKE_PREFIX_PATH=<install prefix>
cmake_minimum_required(VERSION 3.25)
project(cats_consumer LANGUAGES CXX)

find_package(cats 0.1 REQUIRED)
# The config must come from the install under test, not from a build tree or the system.
if(DEFINED CATS_EXPECTED_PREFIX)
  file(REAL_PATH "${cats_DIR}" cats_dir_real)
  file(REAL_PATH "${CATS_EXPECTED_PREFIX}" prefix_real)
  string(FIND "${cats_dir_real}" "${prefix_real}/" at)
  if(NOT at EQUAL 0)
    message(FATAL_ERROR "cats found at ${cats_DIR}, expected under ${CATS_EXPECTED_PREFIX}")
  endif()
endif()

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE cats::cats)
