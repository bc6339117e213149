# A free-space move: no obstacles, a diagonal climb. Table 4.1 parameters.
format: slung-scenario/1
name: free
system: single
vehicle: {mass: 2.473, radius: 0.35, height: 0.3, attitude_response: {a: -7.904, b: 7.979}}
load: {mass: 0.152, radius: 0.05}
cable: {length: 1.2, radius: 0.1}
start: {load_position: [0, 0, 1.0]}
goal: {load_position: [4, 2, 1.5]}
obstacles: []
