# expect: exit 1
format: slung-scenario/1
system: team
vehicle: {mass: 0.762, radius: 0.2, height: 0.15}
load: {mass: 0.976, radius: 0.1}
cable: {length: 1.0, radius: 0.02}
vehicles: {count: 3, min_separation: 0.6}
start: {load_position: [0, 0, 1]}
goal: {load_position: [4, 0, 1]}
world: {bounds: [[-2, -3, 0], [6, 3, 3]]}
obstacles:
  - {shape: ellipsoid, name: plain, center: [2, 0, 2.6], semi_axes: [1e6, 1e6, 0.2]}
