# libFuzzer target for the scenario loader (CATS_BUILD_FUZZ: clang, with CATS_SANITIZE).
#   build/tests/fuzz/fuzz_scenario -dict=build/tests/fuzz/scenario.dict -max_total_time=60 CORPUS scenarios
# CORPUS is a folder of your own; scenarios/ seeds it. scripts/test.sh runs it this way.
add_executable(fuzz_scenario fuzz_scenario.cpp)
target_link_libraries(fuzz_scenario PRIVATE cats::cats)
cats_warnings(fuzz_scenario)
target_compile_options(fuzz_scenario PRIVATE -fsanitize=fuzzer)
target_link_options(fuzz_scenario PRIVATE -fsanitize=fuzzer)

# The dictionary: section and key names, read from the loader's sources and the scenarios.
file(GLOB CATS_FUZZ_DICT_INPUTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/scenario/*.cpp
     ${PROJECT_SOURCE_DIR}/scenarios/*.toml)
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/scenario.dict
  COMMAND ${CMAKE_COMMAND} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/scenario.dict
          "-DINPUTS=${CATS_FUZZ_DICT_INPUTS}" -P ${CMAKE_CURRENT_SOURCE_DIR}/make_dict.cmake
  DEPENDS ${CATS_FUZZ_DICT_INPUTS} ${CMAKE_CURRENT_SOURCE_DIR}/make_dict.cmake
  COMMENT "fuzz: scenario.dict from the loader's names" VERBATIM)
add_custom_target(fuzz_scenario_dict ALL DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/scenario.dict)
add_dependencies(fuzz_scenario fuzz_scenario_dict)

# Every shipped scenario, once through the fuzz entry (no fuzzing): it must not crash.
if(CATS_BUILD_TESTS)
  # regressions/: inputs the fuzzer once crashed on (kept as they were found, plus a minimal one).
  file(GLOB CATS_FUZZ_SEEDS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scenarios/*.toml
       ${CMAKE_CURRENT_SOURCE_DIR}/regressions/*.toml)
  add_test(NAME fuzz_scenario_seeds COMMAND fuzz_scenario ${CATS_FUZZ_SEEDS})
  set_tests_properties(fuzz_scenario_seeds PROPERTIES TIMEOUT 120 LABELS fuzz)
endif()
