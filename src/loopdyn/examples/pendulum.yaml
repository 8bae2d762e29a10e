# loopdyn model file (format 1); see docs/model-format.md
loopdyn: 1
name: pendulum
description: IFToMM A01 simple pendulum, Cartesian coordinates and a link constraint
parameters:
  L: {value: 1.0, unit: m}
  m: {value: 1.0, unit: kg}
  g: {value: 9.81, unit: m/s^2}
coordinates:
  x: {role: end_effector, guess: 1.0, unit: m}
  y: {role: end_effector, guess: 0.0, unit: m}
frames:
  bob: {parent: N, transform: 'trans(x, y, 0)'}
bodies:
- name: bob
  frame: bob
  mass: m
  com: [0, 0, 0]
  inertia: [0, 0, 0]
loops: []
constraints:
- {name: link, expr: -L**2 + x**2 + y**2}
loads:
- type: gravity
  vector: [0, -g, 0]
actuators: []
end_effector: bob
simulations:
  release:
    duration: 10.0
    initial: {x: 1.0, y: 0.0}
    speeds: {}
    inputs: {}
