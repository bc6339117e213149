# The primitives of the warehouse map example (docs/maps.md): a 20 x 12 m hall, 4 m high, with
# two racks along the aisle and a pallet stack in it. Not planned itself: `slung voxelize` turns
# its obstacles into the OctoMap examples/maps/warehouse.bt that examples/warehouse_map.yaml plans on:
#   ./build/bin/slung voxelize examples/warehouse_primitives.yaml -o examples/maps/warehouse.bt --resolution 0.1
format: slung-scenario/1
name: warehouse_primitives
system: single
vehicle: {mass: 2.473, radius: 0.35, height: 0.3, attitude_response: {a: -7.904, b: 7.979}}
load: {mass: 0.152, radius: 0.05}
cable: {length: 1.2, radius: 0.1}
start: {load_position: [1, 0, 1.3]}
goal: {load_position: [19, 0, 1.3]}
world: {bounds: [[-0.5, -6, 0], [20.5, 6, 4]]}
obstacles:
  - {name: wall_south, shape: box, min: [-0.5, -6, 0], max: [20.5, -5.8, 4]}
  - {name: wall_north, shape: box, min: [-0.5, 5.8, 0], max: [20.5, 6, 4]}
  - {name: rack_south, shape: box, min: [3, -2.6, 0], max: [17, -2.0, 3]}
  - {name: rack_north, shape: box, min: [3, 2.0, 0], max: [17, 2.6, 3]}
  - {name: pallets, shape: box, min: [9.5, -0.2, 0], max: [10.5, 0.8, 1.2]}
  - {name: beam, shape: box, min: [6, -2.6, 3.0], max: [6.3, 2.6, 3.3]}
