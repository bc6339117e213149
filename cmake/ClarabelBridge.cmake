# Clarabel bridge: builds the Rust C-ABI crate rust/slung_clarabel (clarabel from crates.io) with
# cargo into the build tree and creates the `team` module on top of it.
# Sets SLUNG_TEAM_AVAILABLE (ON when the team module exists). Without cargo the team planner is
# skipped with a message (the rest of slung builds as usual).
find_program(SLUNG_CARGO cargo HINTS $ENV{HOME}/.cargo/bin /root/.cargo/bin)
if(NOT SLUNG_CARGO OR NOT EXISTS "${SLUNG_CARGO}")
  message(STATUS "slung: cargo not found -> team planner (Clarabel bridge) disabled")
  set(SLUNG_TEAM_AVAILABLE OFF)
  return()
endif()

set(_slung_crate_dir ${PROJECT_SOURCE_DIR}/rust/slung_clarabel)
# Another build tree's cargo directory may be shared (scripts/test.sh: the sanitizer build links
# the Release build's archive; the Rust crate is not instrumented either way).
set(SLUNG_CARGO_TARGET_DIR "${CMAKE_BINARY_DIR}/cargo" CACHE PATH "cargo's target directory for the Clarabel bridge")
set(_slung_cargo_target ${SLUNG_CARGO_TARGET_DIR})
set(_slung_clarabel_lib ${_slung_cargo_target}/release/${CMAKE_STATIC_LIBRARY_PREFIX}slung_clarabel${CMAKE_STATIC_LIBRARY_SUFFIX})
file(GLOB _slung_crate_srcs CONFIGURE_DEPENDS ${_slung_crate_dir}/src/*.rs)

add_custom_command(
  OUTPUT ${_slung_clarabel_lib}
  COMMAND ${CMAKE_COMMAND} -E env CARGO_TARGET_DIR=${_slung_cargo_target}
          ${SLUNG_CARGO} build --release --locked --quiet
          --manifest-path ${_slung_crate_dir}/Cargo.toml
  DEPENDS ${_slung_crate_srcs} ${_slung_crate_dir}/Cargo.toml ${_slung_crate_dir}/Cargo.lock
  WORKING_DIRECTORY ${_slung_crate_dir}
  COMMENT "cargo build slung_clarabel (Clarabel bridge)"
  VERBATIM)
add_custom_target(slung_clarabel_build DEPENDS ${_slung_clarabel_lib})

add_library(slung_clarabel_bridge STATIC IMPORTED GLOBAL)
set_target_properties(slung_clarabel_bridge PROPERTIES IMPORTED_LOCATION ${_slung_clarabel_lib})
target_link_libraries(slung_clarabel_bridge INTERFACE Threads::Threads ${CMAKE_DL_LIBS} m)
add_dependencies(slung_clarabel_bridge slung_clarabel_build)

# Build tree: the imported target. Installed package: the archive is installed next to the
# slung libraries and linked by path.
get_filename_component(_slung_clarabel_name ${_slung_clarabel_lib} NAME)
install(FILES ${_slung_clarabel_lib} DESTINATION ${CMAKE_INSTALL_LIBDIR})
# Its module deps (sim, flatness, ...) are declared in cmake/SlungModules.cmake.
slung_module(team EXTRA_LIBS
  $<BUILD_INTERFACE:slung_clarabel_bridge>
  $<INSTALL_INTERFACE:$<INSTALL_PREFIX>/${CMAKE_INSTALL_LIBDIR}/${_slung_clarabel_name}>
  Threads::Threads ${CMAKE_DL_LIBS} m)
add_dependencies(slung_team slung_clarabel_build)
# Unity builds (scripts/test.sh's sanitizer build): the two largest translation units compile on
# their own, beside the rest (together with the others they would be one long serial job).
set_source_files_properties(${PROJECT_SOURCE_DIR}/src/team/tension.cpp ${PROJECT_SOURCE_DIR}/src/team/load_trajectory.cpp
  PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
target_compile_definitions(slung_team PUBLIC SLUNG_HAVE_TEAM=1)
set(SLUNG_TEAM_AVAILABLE ON)
message(STATUS "slung: team planner enabled (cargo: ${SLUNG_CARGO})")
