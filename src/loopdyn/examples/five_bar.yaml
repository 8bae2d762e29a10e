# loopdyn model file (format 1); see docs/model-format.md
loopdyn: 1
name: five_bar
description: planar 5R parallel robot (benchmark mechanism)
parameters:
  d: {value: 0.25, unit: m}
  L1: {value: 0.2, unit: m}
  L2: {value: 0.25, unit: m}
  m1: {value: 0.3, unit: kg}
  m2: {value: 0.2, unit: kg}
  mP: {value: 0.1, unit: kg}
  g: {value: 9.81, unit: m/s^2}
coordinates:
  x: {role: end_effector, guess: 0.0, unit: m}
  y: {role: end_effector, guess: 0.3, unit: m}
  theta1: {role: actuator, guess: 2.053, unit: rad}
  theta2: {role: actuator, guess: 1.089, unit: rad}
  beta1: {role: auxiliary, guess: 0.514, unit: rad}
  beta2: {role: auxiliary, guess: 2.628, unit: rad}
frames:
  P: {parent: N, transform: 'trans(x, y, 0)'}
  proximal1: {parent: N, transform: 'trans(-d/2, 0, 0) * rot_z(theta1)'}
  distal1: {parent: proximal1, transform: 'trans(L1, 0, 0) * rot_z(beta1 - theta1)'}
  distal1_end: {parent: distal1, transform: 'trans(L2, 0, 0)'}
  proximal2: {parent: N, transform: 'trans(d/2, 0, 0) * rot_z(theta2)'}
  distal2: {parent: proximal2, transform: 'trans(L1, 0, 0) * rot_z(beta2 - theta2)'}
  distal2_end: {parent: distal2, transform: 'trans(L2, 0, 0)'}
bodies:
- name: P
  frame: P
  mass: mP
  com: [0, 0, 0]
  inertia: [0, 0, 0]
- name: proximal1
  frame: proximal1
  mass: m1
  com: [L1/2, 0, 0]
  inertia: [0, L1**2*m1/12, L1**2*m1/12]
- name: distal1
  frame: distal1
  mass: m2
  com: [L2/2, 0, 0]
  inertia: [0, L2**2*m2/12, L2**2*m2/12]
- name: proximal2
  frame: proximal2
  mass: m1
  com: [L1/2, 0, 0]
  inertia: [0, L1**2*m1/12, L1**2*m1/12]
- name: distal2
  frame: distal2
  mass: m2
  com: [L2/2, 0, 0]
  inertia: [0, L2**2*m2/12, L2**2*m2/12]
loops:
- name: chain1
  a: distal1_end
  b: P
  components: [x, y]
- name: chain2
  a: distal2_end
  b: P
  components: [x, y]
loads:
- type: gravity
  vector: [0, -g, 0]
actuators:
- {name: tau1, joint: theta1, unit: N m}
- {name: tau2, joint: theta2, unit: N m}
end_effector: P
trajectories:
  circle:
    duration: 1.0
    motion: {x: 0.05*sin(2*pi*t), y: 0.35 - 0.05*cos(2*pi*t)}
