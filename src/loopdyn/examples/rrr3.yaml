# loopdyn model file (format 1); see docs/model-format.md
loopdyn: 1
name: rrr3
description: planar 3-RRR parallel robot (Orsino 2016, Fig. 6.2.4)
parameters:
  L: {value: 2.0, unit: m}
  m_link: {value: 0.5, unit: kg}
  m_P: {value: 1.0, unit: kg}
  I_prox: {value: 0.6666666666666666, unit: kg m^2}
  I_dist: {value: 0.16666666666666666, unit: kg m^2}
  I_P: {value: 0.25, unit: kg m^2}
coordinates:
  x: {role: end_effector, guess: 0.0, unit: m}
  y: {role: end_effector, guess: 0.0, unit: m}
  phi: {role: end_effector, guess: 0.0, unit: rad}
  theta1: {role: actuator, guess: 2.0943951023931953, unit: rad}
  theta2: {role: actuator, guess: -2.0943951023931953, unit: rad}
  theta3: {role: actuator, guess: 0.0, unit: rad}
  beta1: {role: auxiliary, guess: -2.0943951023931953, unit: rad}
  beta2: {role: auxiliary, guess: 0.0, unit: rad}
  beta3: {role: auxiliary, guess: 2.0943951023931953, unit: rad}
frames:
  platform: {parent: N, transform: 'trans(x, y, 0) * rot_z(phi)'}
  proximal1: {parent: N, transform: 'trans(3, 0, 0) * rot_z(theta1)'}
  distal1: {parent: proximal1, transform: 'trans(L, 0, 0) * rot_z(beta1 - theta1)'}
  distal1_end: {parent: distal1, transform: 'trans(L, 0, 0)'}
  c1: {parent: platform, transform: 'trans(1, 0, 0)'}
  proximal2: {parent: N, transform: 'trans(-3/2, 3*sqrt(3)/2, 0) * rot_z(theta2)'}
  distal2: {parent: proximal2, transform: 'trans(L, 0, 0) * rot_z(beta2 - theta2)'}
  distal2_end: {parent: distal2, transform: 'trans(L, 0, 0)'}
  c2: {parent: platform, transform: 'trans(-1/2, sqrt(3)/2, 0)'}
  proximal3: {parent: N, transform: 'trans(-3/2, -3*sqrt(3)/2, 0) * rot_z(theta3)'}
  distal3: {parent: proximal3, transform: 'trans(L, 0, 0) * rot_z(beta3 - theta3)'}
  distal3_end: {parent: distal3, transform: 'trans(L, 0, 0)'}
  c3: {parent: platform, transform: 'trans(-1/2, -sqrt(3)/2, 0)'}
bodies:
- name: platform
  frame: platform
  mass: m_P
  com: [0, 0, 0]
  inertia: [I_P/2, I_P/2, I_P]
- name: proximal1
  frame: proximal1
  mass: m_link
  com: [0, 0, 0]
  inertia: [0, I_prox, I_prox]
- name: distal1
  frame: distal1
  mass: m_link
  com: [L/2, 0, 0]
  inertia: [0, I_dist, I_dist]
- name: proximal2
  frame: proximal2
  mass: m_link
  com: [0, 0, 0]
  inertia: [0, I_prox, I_prox]
- name: distal2
  frame: distal2
  mass: m_link
  com: [L/2, 0, 0]
  inertia: [0, I_dist, I_dist]
- name: proximal3
  frame: proximal3
  mass: m_link
  com: [0, 0, 0]
  inertia: [0, I_prox, I_prox]
- name: distal3
  frame: distal3
  mass: m_link
  com: [L/2, 0, 0]
  inertia: [0, I_dist, I_dist]
loops:
- name: leg1
  a: distal1_end
  b: c1
  components: [x, y]
- name: leg2
  a: distal2_end
  b: c2
  components: [x, y]
- name: leg3
  a: distal3_end
  b: c3
  components: [x, y]
loads: []
actuators:
- {name: tau1, joint: theta1, unit: N m}
- {name: tau2, joint: theta2, unit: N m}
- {name: tau3, joint: theta3, unit: N m}
end_effector: platform
trajectories:
  thesis:
    duration: 16.0
    motion: {x: -sin(pi*t/2), y: sin(pi*t/4), phi: pi*sin(pi*t/4)**4/6}
