# loopdyn model file (format 1); see docs/model-format.md
loopdyn: 1
name: n_four_bar
description: 'IFToMM A02 N four-bar, N = 2: 5 bars through a singular position'
parameters:
  L: {value: 1.0, unit: m}
  m: {value: 1.0, unit: kg}
  g: {value: 9.81, unit: m/s^2}
coordinates:
  phi0: {role: end_effector, guess: 1.5707963267948966, unit: rad}
  phi1: {role: auxiliary, guess: 1.5707963267948966, unit: rad}
  phi2: {role: auxiliary, guess: 1.5707963267948966, unit: rad}
  psi1: {role: auxiliary, guess: 0.0, unit: rad}
  psi2: {role: auxiliary, guess: 0.0, unit: rad}
frames:
  crank0: {parent: N, transform: rot_z(phi0)}
  tip0: {parent: crank0, transform: 'trans(L, 0, 0)'}
  crank1: {parent: N, transform: 'trans(L, 0, 0) * rot_z(phi1)'}
  tip1: {parent: crank1, transform: 'trans(L, 0, 0)'}
  crank2: {parent: N, transform: 'trans(2*L, 0, 0) * rot_z(phi2)'}
  tip2: {parent: crank2, transform: 'trans(L, 0, 0)'}
  coupler1: {parent: tip0, transform: rot_z(-phi0 + psi1)}
  coupler1_end: {parent: coupler1, transform: 'trans(L, 0, 0)'}
  coupler2: {parent: tip1, transform: rot_z(-phi1 + psi2)}
  coupler2_end: {parent: coupler2, transform: 'trans(L, 0, 0)'}
bodies:
- name: crank0
  frame: crank0
  mass: m
  com: [L/2, 0, 0]
  inertia: [0, L**2*m/12, L**2*m/12]
- name: crank1
  frame: crank1
  mass: m
  com: [L/2, 0, 0]
  inertia: [0, L**2*m/12, L**2*m/12]
- name: crank2
  frame: crank2
  mass: m
  com: [L/2, 0, 0]
  inertia: [0, L**2*m/12, L**2*m/12]
- name: coupler1
  frame: coupler1
  mass: m
  com: [L/2, 0, 0]
  inertia: [0, L**2*m/12, L**2*m/12]
- name: coupler2
  frame: coupler2
  mass: m
  com: [L/2, 0, 0]
  inertia: [0, L**2*m/12, L**2*m/12]
loops:
- name: loop1
  a: coupler1_end
  b: tip1
  components: [x, y]
- name: loop2
  a: coupler2_end
  b: tip2
  components: [x, y]
loads:
- type: gravity
  vector: [0, -g, 0]
actuators: []
end_effector: tip0
simulations:
  benchmark:
    duration: 10.0
    initial:
      phi0: 1.5707963267948966
      phi1: 1.5707963267948966
      phi2: 1.5707963267948966
      psi1: 0.0
      psi2: 0.0
    speeds: {phi0: -1.0, phi1: -1.0, phi2: -1.0}
    inputs: {}
