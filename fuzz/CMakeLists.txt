# libFuzzer targets (clang only): the scenario parser and the result reader. Configure a build
# of their own, e.g. (scripts/test.sh does this):
#   cmake -S . -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DSLUNG_BUILD_FUZZ=ON \
#         -DSLUNG_BUILD_TESTS=OFF -DSLUNG_BUILD_VIEWER=OFF -DSLUNG_BUILD_TEAM=OFF
#   cmake --build build-fuzz --target fuzz_scenario fuzz_result && ctest --test-dir build-fuzz
# Each ctest entry runs one target for SLUNG_FUZZ_SECONDS on a scratch copy of the committed seed
# corpus (fuzz/corpus/<target>); docs/fuzzing.md has the longer release run.
set(SLUNG_FUZZ_SECONDS 30 CACHE STRING "seconds per fuzz target in the ctest run")
foreach(target scenario result)
  add_executable(fuzz_${target} ${target}_fuzz.cpp)
  target_link_libraries(fuzz_${target} PRIVATE slung_io)
  target_compile_options(fuzz_${target} PRIVATE ${SLUNG_WARNINGS})
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  add_test(NAME fuzz_${target}
    COMMAND ${CMAKE_COMMAND} -DFUZZER=$<TARGET_FILE:fuzz_${target}>
      -DSEEDS=${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/corpus-${target}
      -DSECONDS=${SLUNG_FUZZ_SECONDS} -P ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.cmake)
  set_tests_properties(fuzz_${target} PROPERTIES LABELS fuzz TIMEOUT 600)
endforeach()
