# Scenario 2 of the seed (Section 4.1): three vertical obstacles in a zigzag force a slalom.
# Table 4.1 parameters.
format: slung-scenario/1
name: zigzag
system: single
vehicle: {mass: 2.473, radius: 0.35, height: 0.3, attitude_response: {a: -7.904, b: 7.979}}
load: {mass: 0.152, radius: 0.05}
cable: {length: 1.2, radius: 0.1}
start: {load_position: [0, 0, 1.0]}
goal: {load_position: [7, 0, 1.0]}
obstacles:
  - {name: left, shape: cylinder, center: [2.0, 0.6], radius: 0.3, z_range: [0, 3]}
  - {name: middle, shape: cylinder, center: [3.5, -0.6], radius: 0.3, z_range: [0, 3]}
  - {name: right, shape: cylinder, center: [5.0, 0.6], radius: 0.3, z_range: [0, 3]}
