cmake_minimum_required(VERSION 3.25)
project(slung VERSION 0.1.0 LANGUAGES CXX)

option(SLUNG_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SLUNG_BUILD_REGRESSION_TESTS "With SLUNG_BUILD_TESTS: also the regression suite tests/regression/ (label regression)" ON)
option(SLUNG_BUILD_BENCH "Build Google Benchmark benchmarks" OFF)
option(SLUNG_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(SLUNG_BUILD_FUZZ "Build the libFuzzer targets in fuzz/ (clang; implies the sanitizers)" OFF)
option(SLUNG_BUILD_VIEWER "Bundle the HTML viewer with npm (needs node/npm)" ON)
option(SLUNG_BUILD_TEAM "Build the team planner (needs cargo for the Clarabel bridge)" ON)
option(SLUNG_BUILD_PYTHON "Build the Python package's module (nanobind, python/; docs/python.md) and its pytest suite" OFF)
option(SLUNG_REQUIRE_TEAM "Fail when the team planner cannot be built (no cargo) instead of leaving it out" OFF)
option(SLUNG_NATIVE_ARCH "Compile for the build machine's CPU (-march=native: AVX/FMA for Eigen); OFF for portable binaries" ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
# Maps (docs/maps.md): OctoMap files through liboctomap, spatial queries through nanoflann
# (header-only; Debian's libnanoflann-dev installs /usr/include/nanoflann.hpp).
find_package(octomap REQUIRED)
find_path(NANOFLANN_INCLUDE_DIR nanoflann.hpp REQUIRED)

set(SLUNG_WARNINGS -Wall -Wextra -Wpedantic -Wno-unused-parameter)
# GCC 12's AVX-512 headers implement _mm256_undefined_pd as `__m256d __Y = __Y;`, which
# -W(maybe-)uninitialized reports at every Eigen reduction inlined into our code (GCC bug 105593,
# fixed in GCC 13): a false positive in a system header, silenced for that compiler only.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13 AND SLUNG_NATIVE_ARCH)
  list(APPEND SLUNG_WARNINGS -Wno-maybe-uninitialized -Wno-uninitialized)
endif()
if(SLUNG_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SLUNG_BUILD_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
  endif()
  # Coverage instrumentation for everything; the fuzz targets link libFuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link)
  set(SLUNG_SANITIZE ON)
endif()
if(SLUNG_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# One static library per module (src/<module>/*.cpp, include/slung/<module>/); slung::slung links
# them all. Modules depend one way; the graph is declared once, in cmake/SlungModules.cmake (each
# module's deps, which slung_module() links), and the ctest entry ModuleLayering fails when a module
# includes a header of a module it does not depend on. Layers (each module above all of its deps):
#   core -> model/geometry/bernstein/flatness -> plan/io -> control/scenes/view -> sim -> team -> jobs
# with two branches: plan (model, geometry) -> control -> sim -> team (also bernstein, flatness)
# -> jobs (the CLI's jobs; team optional), and
# io (geometry) -> scenes, view. io does not depend on the planner or the simulator.
include(cmake/SlungModules.cmake)
set(SLUNG_MODULE_TARGETS "")
function(slung_module name)
  cmake_parse_arguments(M "" "" "EXTRA_LIBS;EXTRA_SOURCES" ${ARGN})
  if(M_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "slung_module(${name}): unexpected arguments '${M_UNPARSED_ARGUMENTS}' "
      "(a module's deps are declared in cmake/SlungModules.cmake)")
  endif()
  if(NOT name IN_LIST SLUNG_MODULES)
    message(FATAL_ERROR "slung_module(${name}): not a module in cmake/SlungModules.cmake")
  endif()
  set(M_DEPS "")
  foreach(d IN LISTS SLUNG_MODULE_DEPS_${name})
    if(d IN_LIST SLUNG_OPTIONAL_MODULES AND NOT TARGET slung_${d})
      continue()  # an optional module that this build does not have (team without cargo)
    endif()
    list(APPEND M_DEPS slung_${d})
  endforeach()
  file(GLOB srcs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${name}/*.cpp)
  if(NOT srcs AND NOT M_EXTRA_SOURCES)
    # A module with headers only (or not written yet) is an interface library.
    add_library(slung_${name} INTERFACE)
    set(scope INTERFACE)
  else()
    add_library(slung_${name} STATIC ${srcs} ${M_EXTRA_SOURCES})
    set_target_properties(slung_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
    target_compile_options(slung_${name} PRIVATE ${SLUNG_WARNINGS})
    set(scope PUBLIC)
  endif()
  set_target_properties(slung_${name} PROPERTIES EXPORT_NAME ${name})
  target_include_directories(slung_${name} ${scope}
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(slung_${name} ${scope} ${M_DEPS} ${M_EXTRA_LIBS})
  add_library(slung::${name} ALIAS slung_${name})
  set(SLUNG_MODULE_TARGETS ${SLUNG_MODULE_TARGETS} slung_${name} PARENT_SCOPE)
endfunction()

slung_module(core EXTRA_LIBS Eigen3::Eigen fmt::fmt nlohmann_json::nlohmann_json)
# -march=native is PUBLIC (it reaches everything that links slung, the exported package included):
# Eigen's fixed-size types must have the same alignment and vectorization in every translation unit.
if(SLUNG_NATIVE_ARCH)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native SLUNG_HAS_MARCH_NATIVE)
  if(SLUNG_HAS_MARCH_NATIVE)
    target_compile_options(slung_core PUBLIC -march=native)
  else()
    message(STATUS "slung: the compiler does not accept -march=native; building for the generic target")
  endif()
endif()
slung_module(solver)
slung_module(model)
slung_module(map EXTRA_LIBS octomap octomath)
target_include_directories(slung_map SYSTEM PRIVATE ${NANOFLANN_INCLUDE_DIR})
slung_module(geometry)
slung_module(bernstein)
slung_module(flatness)
slung_module(plan)
slung_module(control)
slung_module(sim EXTRA_LIBS Threads::Threads)

set(SLUNG_TEAM_AVAILABLE OFF)
if(SLUNG_BUILD_TEAM)
  include(cmake/ClarabelBridge.cmake OPTIONAL RESULT_VARIABLE _clarabel_cmake)
endif()

if(SLUNG_REQUIRE_TEAM AND NOT SLUNG_TEAM_AVAILABLE)
  message(FATAL_ERROR "slung: the team planner is required (SLUNG_REQUIRE_TEAM, set by pyproject.toml for "
    "`pip install .`) but cargo was not found: install a Rust toolchain (https://rustup.rs or Debian's cargo)")
endif()

slung_module(io EXTRA_LIBS yaml-cpp)
# Seeded scene generators (benchmarks, tests, `slung scene`): text through the io reader.
slung_module(scenes)

# HTML viewer (TypeScript bundled by npm at build time, embedded in the library): cmake/Viewer.cmake.
if(SLUNG_BUILD_VIEWER)
  include(cmake/Viewer.cmake)
else()
  slung_module(view)  # render_view_html reports that the viewer is not built
endif()

# The CLI jobs (plan / simulate / bench of both systems), above sim and team (linked when built).
slung_module(jobs)

add_library(slung INTERFACE)
add_library(slung::slung ALIAS slung)
target_link_libraries(slung INTERFACE ${SLUNG_MODULE_TARGETS})

add_subdirectory(apps/slung)

if(SLUNG_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SLUNG_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(SLUNG_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(SLUNG_BUILD_FUZZ)
  enable_testing()
  add_subdirectory(fuzz)
endif()

# Install and export the CMake package slung::slung.
include(CMakePackageConfigHelpers)
install(DIRECTORY include/slung DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS slung ${SLUNG_MODULE_TARGETS} EXPORT slungTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(EXPORT slungTargets NAMESPACE slung:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/slung)
configure_package_config_file(cmake/slungConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/slungConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/slung)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/slungConfigVersion.cmake COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/slungConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/slungConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/slung)
