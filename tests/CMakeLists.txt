find_package(GTest REQUIRED)
include(GoogleTest)
# One test executable per module folder tests/unit/<module>/ so that a module can be built and run alone:
#   cmake --build build --target test_model && ./build/tests/test_model
file(GLOB unit_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/unit/*)
# Every unit test executable (scripts/test.sh's sanitizer build builds this target only).
add_custom_target(slung_unit_tests)
foreach(dir ${unit_dirs})
  if(IS_DIRECTORY ${dir})
    get_filename_component(mod ${dir} NAME)
    file(GLOB tsrcs CONFIGURE_DEPENDS ${dir}/*.cpp)
    if(tsrcs AND NOT TARGET slung_${mod})
      message(STATUS "slung: tests/unit/${mod} skipped (module '${mod}' is not part of this build)")
    elseif(tsrcs)
      add_executable(test_${mod} ${tsrcs})
      target_compile_options(test_${mod} PRIVATE ${SLUNG_WARNINGS})
      target_link_libraries(test_${mod} PRIVATE slung::slung GTest::gtest GTest::gtest_main)
      target_include_directories(test_${mod} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})  # support/
      target_compile_definitions(test_${mod} PRIVATE SLUNG_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
        SLUNG_CLI="$<TARGET_FILE:slung_cli>")
      gtest_discover_tests(test_${mod} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${mod})
      add_dependencies(slung_unit_tests test_${mod})
    endif()
  endif()
endforeach()
file(GLOB rsrcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/regression/*.cpp)
if(rsrcs AND SLUNG_BUILD_REGRESSION_TESTS)
  add_executable(test_regression ${rsrcs})
  target_compile_options(test_regression PRIVATE ${SLUNG_WARNINGS})
  target_link_libraries(test_regression PRIVATE slung::slung GTest::gtest GTest::gtest_main)
  target_include_directories(test_regression PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(test_regression PRIVATE SLUNG_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SLUNG_CLI="$<TARGET_FILE:slung_cli>")
  add_dependencies(test_regression slung_cli)
  gtest_discover_tests(test_regression DISCOVERY_TIMEOUT 60 PROPERTIES LABELS regression)
endif()
# Module layering: every #include "slung/<x>/..." in src/<m>/ and include/slung/<m>/ must name <m> or
# a module that <m> depends on in cmake/SlungModules.cmake (the same table the link deps come from).
add_test(NAME ModuleLayering
  COMMAND ${CMAKE_COMMAND} -DSLUNG_SOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/cmake/check_module_deps.cmake)
set_tests_properties(ModuleLayering PROPERTIES LABELS unit TIMEOUT 30)
