# Scenario 1 of the seed (Section 4.1): two horizontal obstacles with a vertical gap of 1.35 m,
# shorter than the 1.40 m from the top of the vehicle to the bottom of the load
# (h_M/2 + l + r_L = 0.15 + 1.2 + 0.05), so the cable must tilt to pass. Table 4.1 parameters.
format: slung-scenario/1
name: gap
system: single
vehicle: {mass: 2.473, radius: 0.35, height: 0.3, attitude_response: {a: -7.904, b: 7.979}}
load: {mass: 0.152, radius: 0.05}
cable: {length: 1.2, radius: 0.1}
start: {load_position: [0, 0, 1.3]}
goal: {load_position: [6, 0, 1.3]}
obstacles:
  - {name: upper, shape: ellipsoid, center: [3, 0, 2.6], semi_axes: [0.2, 2.5, 0.3], yaw_deg: 0}
  - {name: lower, shape: ellipsoid, center: [3, 0, 0.45], semi_axes: [0.2, 2.5, 0.5], yaw_deg: 0}
