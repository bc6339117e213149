# The built-in default scenario of `slung demo` is examples/gap.yaml, embedded at configure time.
file(READ ${PROJECT_SOURCE_DIR}/examples/gap.yaml SLUNG_DEMO_SCENARIO)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/demo_scenario.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/demo_scenario.hpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/examples/gap.yaml)

file(GLOB app_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(slung_cli ${app_srcs})
set_target_properties(slung_cli PROPERTIES OUTPUT_NAME slung RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_include_directories(slung_cli PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_compile_options(slung_cli PRIVATE ${SLUNG_WARNINGS})
target_link_libraries(slung_cli PRIVATE slung::slung CLI11::CLI11)
install(TARGETS slung_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
