# The module graph of slung: the one place that says which module may use which.
#
# Read by the top CMakeLists.txt (slung_module() links each slung_<name> to slung_<dep> for the
# deps listed here) and by the ctest entry ModuleLayering (cmake/check_module_deps.cmake), which
# fails when a file in src/<m>/ or include/slung/<m>/ includes "slung/<x>/..." and <x> is neither
# <m> nor a module <m> depends on, directly or transitively, in this table.
#
# SLUNG_MODULES lists every module, each after all of its deps (the check enforces that, so the
# graph cannot have a cycle). SLUNG_MODULE_DEPS_<m> are the modules whose headers <m> includes
# directly. Layers (a module sits one above its highest dep):
#   0 core
#   1 solver (header-only templates: the model concept, iLQR)
#   1 model (solver)  map (point clouds, OctoMaps, k-d tree)  bernstein  flatness
#   2 geometry (map: clearances to the map's true geometry)
#   2 plan (model, geometry)        io (geometry: YAML reader and JSON writer, no planner)
#   3 control (plan)                scenes (io)    view (io)
#   4 sim (control, plan: the closed-loop harness, sim/closed_loop.hpp, and the single-vehicle
#          simulator on it)
#   5 team (sim: the team simulator runs on the same harness and reuses its body, cable, attitude
#           controller and disturbances; bernstein, flatness, geometry: the team planner)
#   6 jobs (sim, team: the CLI's plan / simulate / bench jobs of both systems)
# A module that is not built (team without cargo) is still checked. Modules in
# SLUNG_OPTIONAL_MODULES may be absent from a build: a module that depends on one links it only
# when it is built (and guards its code with the module's definition, SLUNG_HAVE_TEAM).

set(SLUNG_MODULES core solver model map geometry bernstein flatness plan io control scenes view sim team jobs)
set(SLUNG_OPTIONAL_MODULES team)

set(SLUNG_MODULE_DEPS_core)
set(SLUNG_MODULE_DEPS_solver    core)
set(SLUNG_MODULE_DEPS_model     core solver)
set(SLUNG_MODULE_DEPS_map       core)
set(SLUNG_MODULE_DEPS_geometry  core map)
set(SLUNG_MODULE_DEPS_bernstein core)
set(SLUNG_MODULE_DEPS_flatness  core)
set(SLUNG_MODULE_DEPS_plan      core solver model geometry)
set(SLUNG_MODULE_DEPS_io        core geometry map)
set(SLUNG_MODULE_DEPS_control   core model plan)
set(SLUNG_MODULE_DEPS_scenes    core io)
set(SLUNG_MODULE_DEPS_view      core io)
set(SLUNG_MODULE_DEPS_sim       core model geometry plan control)
set(SLUNG_MODULE_DEPS_team      core geometry bernstein flatness sim)
set(SLUNG_MODULE_DEPS_jobs      core model plan control sim team)
