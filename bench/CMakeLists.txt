# Google Benchmark benchmarks of the single-vehicle planner and the MPC step (bench/README.md).
#   cmake -S . -B build-perf -G Ninja -DSLUNG_BUILD_BENCH=ON && cmake --build build-perf --target slung_bench
#   ./build-perf/bench/slung_bench --benchmark_repetitions=1
find_package(benchmark REQUIRED)
add_executable(slung_bench planner_bench.cpp)
target_compile_options(slung_bench PRIVATE ${SLUNG_WARNINGS})
target_link_libraries(slung_bench PRIVATE slung::slung benchmark::benchmark)
target_compile_definitions(slung_bench PRIVATE SLUNG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(slung_bench_stats stats_main.cpp)
target_compile_options(slung_bench_stats PRIVATE ${SLUNG_WARNINGS})
target_link_libraries(slung_bench_stats PRIVATE slung::slung)
target_compile_definitions(slung_bench_stats PRIVATE SLUNG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Team planner success rates on the seeded scene families (docs/team_benchmark.md).
if(TARGET slung_team)
  add_executable(slung_team_scenes team_scenes_main.cpp)
  target_compile_options(slung_team_scenes PRIVATE ${SLUNG_WARNINGS})
  target_link_libraries(slung_team_scenes PRIVATE slung::slung)
endif()

# Single-vehicle plan-to-goal rates on the seeded scene families (docs/planner.md).
add_executable(slung_single_scenes single_scenes_main.cpp)
target_compile_options(slung_single_scenes PRIVATE ${SLUNG_WARNINGS})
target_link_libraries(slung_single_scenes PRIVATE slung::slung)
target_compile_definitions(slung_single_scenes PRIVATE SLUNG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The maps' scaling table (docs/maps.md): reading, indexing and planning against the obstacle
# count and the map size, single and team.
add_executable(slung_map_scaling map_scaling_main.cpp)
target_compile_options(slung_map_scaling PRIVATE ${SLUNG_WARNINGS})
target_link_libraries(slung_map_scaling PRIVATE slung::slung)
target_compile_definitions(slung_map_scaling PRIVATE SLUNG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
