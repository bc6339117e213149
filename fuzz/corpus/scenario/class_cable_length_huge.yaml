# expect: exit 2 key cable.length
format: slung-scenario/1
system: single
vehicle: {mass: 2.473, radius: 0.35, height: 0.3, attitude_response: {a: -7.904, b: 7.979}}
load: {mass: 0.152, radius: 0.05}
cable: {length: 1e9, radius: 0.1}
start: {load_position: [0, 0, 1]}
goal: {load_position: [4, 0, 1]}
obstacles:
  - {shape: cylinder, name: post, center: [2, 0.9], radius: 0.3}
