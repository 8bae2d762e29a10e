# loopdyn model file (format 1); see docs/model-format.md
loopdyn: 1
name: quick_return
description: quick-return mechanism (Orsino 2016, Fig. 6.2.3)
parameters: {}
coordinates:
  theta: {role: actuator, guess: 0.7853981633974483, unit: rad}
  alpha: {role: auxiliary, guess: 1.3258176636680326, unit: rad}
  r: {role: auxiliary, guess: 0.41231056256176607, unit: m}
  gamma: {role: auxiliary, guess: 0.2984989315861793, unit: rad}
  xs: {role: end_effector, guess: 0.8, unit: m}
frames:
  crank: {parent: N, transform: 'trans(0, 3/10, 0) * rot_z(theta)'}
  pin: {parent: crank, transform: 'trans(sqrt(2)/10, 0, 0)'}
  rocker: {parent: N, transform: rot_z(alpha)}
  slot: {parent: rocker, transform: 'trans(r, 0, 0)'}
  rocker_tip: {parent: rocker, transform: 'trans(3*sqrt(17)/20, 0, 0)'}
  coupler: {parent: rocker_tip, transform: rot_z(-alpha + gamma)}
  coupler_end: {parent: coupler, transform: 'trans(sqrt(185)/20, 0, 0)'}
  slider: {parent: N, transform: 'trans(xs, 4/5, 0)'}
bodies:
- name: crank
  frame: crank
  mass: 1/5
  com: [0, 0, 0]
  inertia: [0, 1/1500, 1/1500]
- name: rocker
  frame: rocker
  mass: 2/5
  com: [3*sqrt(17)/40, 0, 0]
  inertia: [0, 1/240, 1/240]
- name: coupler
  frame: coupler
  mass: 1/5
  com: [sqrt(185)/40, 0, 0]
  inertia: [0, 1/6000, 1/6000]
- name: slider
  frame: slider
  mass: 1
  com: [0, 0, 0]
  inertia: [0, 0, 0]
loops:
- name: pin in slot
  a: pin
  b: slot
  components: [x, y]
- name: slider
  a: coupler_end
  b: slider
  components: [x, y]
loads: []
actuators:
- {name: tau, joint: theta, unit: N m}
end_effector: slider
trajectories:
  thesis:
    duration: 16.0
    motion: {theta: pi*t/2 + pi/4}
