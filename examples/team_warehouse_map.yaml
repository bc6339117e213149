# The warehouse OctoMap of examples/warehouse_map.yaml for a team of three (docs/maps.md); write
# the map first: ./build/bin/slung voxelize examples/warehouse_primitives.yaml -o examples/maps/warehouse.bt
format: slung-scenario/1
name: team_warehouse_map
system: team
vehicle: {mass: 0.762, radius: 0.2, height: 0.15}
load: {mass: 0.976, radius: 0.1}
cable: {length: 1.0, radius: 0.02}
vehicles: {count: 3, min_separation: 0.6}
start: {load_position: [1, 0, 1.0]}
goal: {load_position: [19, 0, 1.0]}
world: {bounds: [[-0.5, -6, 0], [20.5, 6, 4]]}
map: {octomap: maps/warehouse.bt}
