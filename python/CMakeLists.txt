# The Python package `slung` (docs/python.md): the nanobind module slung._core, built in this tree
# against the same static libraries as the CLI, and the package's Python files copied next to it,
# so that PYTHONPATH=build/python imports the package as `pip install .` installs it.
# scikit-build-core (pyproject.toml) runs this same CMake tree with SKBUILD set and installs the
# component `python` only (no headers, libraries or the `slung` program in the wheel).
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
if(NOT nanobind_ROOT)
  execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
    OUTPUT_VARIABLE nanobind_ROOT OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _nb_rc ERROR_QUIET)
  if(NOT _nb_rc EQUAL 0)
    message(FATAL_ERROR "SLUNG_BUILD_PYTHON: nanobind is not installed for ${Python_EXECUTABLE} "
      "(scripts/setup.sh installs it into .venv from python/requirements.txt; or -DSLUNG_BUILD_PYTHON=OFF)")
  endif()
endif()
find_package(nanobind CONFIG REQUIRED)

nanobind_add_module(slung_python NB_STATIC NB_SUPPRESS_WARNINGS ${CMAKE_CURRENT_SOURCE_DIR}/src/slung_core.cpp)
set_target_properties(slung_python PROPERTIES OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/slung)
target_compile_options(slung_python PRIVATE ${SLUNG_WARNINGS})
target_link_libraries(slung_python PRIVATE slung::slung)

# The pure-Python half, copied into build/python/slung on every build that changes it.
file(GLOB _slung_py CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/slung/*.py)
set(_slung_py_out "")
foreach(f IN LISTS _slung_py)
  get_filename_component(n ${f} NAME)
  set(o ${PROJECT_BINARY_DIR}/python/slung/${n})
  add_custom_command(OUTPUT ${o} COMMAND ${CMAKE_COMMAND} -E copy_if_different ${f} ${o} DEPENDS ${f} VERBATIM)
  list(APPEND _slung_py_out ${o})
endforeach()
add_custom_target(slung_python_files ALL DEPENDS ${_slung_py_out})
add_dependencies(slung_python slung_python_files)

if(SKBUILD)
  install(TARGETS slung_python LIBRARY DESTINATION slung COMPONENT python)
endif()

# pytest, one ctest entry per test file (they run in parallel with the C++ tests), against the
# module above and the CLI of this build.
if(SLUNG_BUILD_TESTS)
  file(GLOB _slung_pytests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
  foreach(f IN LISTS _slung_pytests)
    get_filename_component(n ${f} NAME_WE)
    add_test(NAME python.${n} COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${f}
      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(python.${n} PROPERTIES LABELS python TIMEOUT 600
      ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;SLUNG_CLI=$<TARGET_FILE:slung_cli>;MPLBACKEND=Agg;PYTHONDONTWRITEBYTECODE=1")
  endforeach()
endif()
