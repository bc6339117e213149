# A warehouse as an OctoMap (docs/maps.md): two racks, a pallet stack in the aisle and a beam
# overhead, voxelized at 0.1 m from examples/warehouse_primitives.yaml by
#   ./build/bin/slung voxelize examples/warehouse_primitives.yaml -o examples/maps/warehouse.bt
# (not committed). The planner sees the voxels near the path as boxes and cylinders; the checks
# measure the voxels (balls of radius 0.1 sqrt(3)/2 around their centres).
format: slung-scenario/1
name: warehouse_map
system: single
vehicle: {mass: 2.473, radius: 0.35, height: 0.3, attitude_response: {a: -7.904, b: 7.979}}
load: {mass: 0.152, radius: 0.05}
cable: {length: 1.2, radius: 0.1}
start: {load_position: [1, 0, 1.3]}
goal: {load_position: [19, 0, 1.3]}
world: {bounds: [[-0.5, -6, 0], [20.5, 6, 4]]}
map: {octomap: maps/warehouse.bt}
