# Module layering check (ctest: ModuleLayering). Script mode:
#   cmake -DSLUNG_SOURCE_DIR=<repo> -P cmake/check_module_deps.cmake
# Reads the declared module graph from cmake/SlungModules.cmake (the same file the build uses for
# the modules' link deps) and scans every #include "slung/<x>/..." (or <slung/<x>/...>) in
# src/<m>/ and include/slung/<m>/. Fails when
#   - a module includes a header of a module it does not depend on (directly or transitively),
#   - an include names slung/<x>/ for an <x> that is not a declared module,
#   - an include path contains ".." (it could reach another module unseen),
#   - a folder src/<x>/ or include/slung/<x>/ is not a declared module,
#   - the table itself is inconsistent (unknown dep, or a dep listed after the module: a cycle).
# Declared deps whose headers a module never includes are printed as notes (not a failure).
cmake_minimum_required(VERSION 3.25)
if(NOT SLUNG_SOURCE_DIR)
  get_filename_component(SLUNG_SOURCE_DIR "${CMAKE_CURRENT_LIST_DIR}/.." ABSOLUTE)
endif()
include("${SLUNG_SOURCE_DIR}/cmake/SlungModules.cmake")

set(errors "")
macro(_fail text)
  list(APPEND errors "${text}")
endmacro()

# ---- the table: deps known and listed earlier (so it is acyclic), transitive closure, layers
set(seen "")
foreach(m IN LISTS SLUNG_MODULES)
  set(closure_${m} "")
  set(layer_${m} 0)
  foreach(d IN LISTS SLUNG_MODULE_DEPS_${m})
    if(NOT d IN_LIST SLUNG_MODULES)
      _fail("cmake/SlungModules.cmake: ${m} depends on '${d}', which is not in SLUNG_MODULES")
    elseif(NOT d IN_LIST seen)
      _fail("cmake/SlungModules.cmake: ${m} depends on ${d}, which is listed after it in SLUNG_MODULES (each module comes after its deps: is there a cycle?)")
    else()
      list(APPEND closure_${m} ${d} ${closure_${d}})
      math(EXPR l "${layer_${d}} + 1")
      if(l GREATER layer_${m})
        set(layer_${m} ${l})
      endif()
    endif()
  endforeach()
  if(closure_${m})
    list(REMOVE_DUPLICATES closure_${m})
  endif()
  list(APPEND seen ${m})
endforeach()

# ---- every module folder is declared
foreach(root src include/slung)
  file(GLOB entries LIST_DIRECTORIES true RELATIVE "${SLUNG_SOURCE_DIR}/${root}" "${SLUNG_SOURCE_DIR}/${root}/*")
  foreach(e IN LISTS entries)
    if(IS_DIRECTORY "${SLUNG_SOURCE_DIR}/${root}/${e}" AND NOT e IN_LIST SLUNG_MODULES)
      _fail("${root}/${e}/ is not a module in cmake/SlungModules.cmake")
    endif()
  endforeach()
endforeach()

# ---- the includes
set(nfiles 0)
foreach(m IN LISTS SLUNG_MODULES)
  set(used_${m} "")
  file(GLOB_RECURSE files RELATIVE "${SLUNG_SOURCE_DIR}"
    "${SLUNG_SOURCE_DIR}/src/${m}/*.cpp" "${SLUNG_SOURCE_DIR}/src/${m}/*.cc"
    "${SLUNG_SOURCE_DIR}/src/${m}/*.hpp" "${SLUNG_SOURCE_DIR}/src/${m}/*.h"
    "${SLUNG_SOURCE_DIR}/src/${m}/*.inl" "${SLUNG_SOURCE_DIR}/src/${m}/*.ipp"
    "${SLUNG_SOURCE_DIR}/include/slung/${m}/*.hpp" "${SLUNG_SOURCE_DIR}/include/slung/${m}/*.h"
    "${SLUNG_SOURCE_DIR}/include/slung/${m}/*.inl" "${SLUNG_SOURCE_DIR}/include/slung/${m}/*.ipp")
  foreach(f IN LISTS files)
    math(EXPR nfiles "${nfiles} + 1")
    file(STRINGS "${SLUNG_SOURCE_DIR}/${f}" lines REGEX "^[ \t]*#[ \t]*include[ \t]*[<\"]")
    foreach(line IN LISTS lines)
      if(NOT line MATCHES "#[ \t]*include[ \t]*[<\"]([^>\"]*)[>\"]")
        continue()
      endif()
      set(inc "${CMAKE_MATCH_1}")
      if(inc MATCHES "(^|/)\\.\\.(/|$)")
        _fail("${f} includes ${inc}: a relative path out of its folder (write \"slung/<module>/...\")")
      elseif(inc MATCHES "^slung/([^/]+)/")
        set(t "${CMAKE_MATCH_1}")
        if(t STREQUAL m)
          continue()
        elseif(NOT t IN_LIST SLUNG_MODULES)
          _fail("${f} includes ${inc}, but ${t} is not a module in cmake/SlungModules.cmake")
        elseif(NOT t IN_LIST closure_${m})
          _fail("${f} includes ${inc}, but ${m} does not depend on ${t}")
        else()
          list(APPEND used_${m} ${t})
        endif()
      endif()
    endforeach()
  endforeach()
  foreach(d IN LISTS SLUNG_MODULE_DEPS_${m})
    if(d IN_LIST closure_${m} AND NOT d IN_LIST used_${m})
      message(STATUS "note: ${m} declares a dependency on ${d} but includes none of its headers")
    endif()
  endforeach()
endforeach()

# ---- report
set(max_layer 0)
foreach(m IN LISTS SLUNG_MODULES)
  if(layer_${m} GREATER max_layer)
    set(max_layer ${layer_${m}})
  endif()
endforeach()
set(order "")
foreach(l RANGE ${max_layer})
  set(names "")
  foreach(m IN LISTS SLUNG_MODULES)
    if(layer_${m} EQUAL l)
      list(APPEND names ${m})
    endif()
  endforeach()
  list(JOIN names "/" names)
  list(APPEND order "${names}")
endforeach()
list(JOIN order " -> " order)
message(STATUS "module layers: ${order}")

list(LENGTH errors nerr)
if(nerr GREATER 0)
  foreach(e IN LISTS errors)
    message("${e}")
  endforeach()
  message(FATAL_ERROR "ModuleLayering: ${nerr} violation(s) in ${nfiles} files; "
    "fix the include or the module's deps in cmake/SlungModules.cmake")
endif()
message(STATUS "ModuleLayering: ${nfiles} files, every include follows cmake/SlungModules.cmake")
