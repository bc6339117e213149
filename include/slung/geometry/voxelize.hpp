#pragma once
// A scenario's obstacles as occupied voxels (the examples' warehouse OctoMap, `slung voxelize`).
#include <vector>

#include "slung/core/scenario.hpp"
#include "slung/core/types.hpp"

namespace slung::geometry {

/// Centres ((i + 1/2) h, (j + 1/2) h, (k + 1/2) h) of the voxels of edge h whose centre lies
/// within h/2 of an obstacle (signed distance), inside world.bounds (or the obstacles' extent,
/// unbounded cylinders cut to the floor .. 10 m above it). Each voxel once, in a fixed order.
std::vector<Vec3> occupied_voxels(const Scenario& sc, double h);

}  // namespace slung::geometry
