# loopdyn model file (format 1); see docs/model-format.md
loopdyn: 1
name: rss_ppap
description: the paper's 2RSS+PPaP 3-dof parallel mechanism (§4)
parameters:
  b: {value: 0.1, unit: m}
  r: {value: 0.12, unit: m}
  l: {value: 0.3, unit: m}
  e: {value: 0.04, unit: m}
  h: {value: 0.25, unit: m}
  delta: {value: 0.05, unit: m}
  m_crank: {value: 0.2, unit: kg}
  m_rod: {value: 0.1, unit: kg}
  m_L1: {value: 0.8, unit: kg}
  m_bar: {value: 0.15, unit: kg}
  m_L3: {value: 0.3, unit: kg}
  m_B: {value: 0.5, unit: kg}
  g: {value: 9.81, unit: m/s^2}
  c_rev: {value: 0.001, unit: N m s/rad}
  c_pri: {value: 15.0, unit: N s/m}
coordinates:
  q1: {role: end_effector, guess: 0.35, unit: m}
  q2: {role: end_effector, guess: 0.0, unit: m}
  q3: {role: end_effector, guess: 0.0, unit: m}
  theta1: {role: actuator, guess: -0.7853981633974483, unit: rad}
  theta2: {role: actuator, guess: 0.7853981633974483, unit: rad}
  alpha1: {role: auxiliary, guess: 0.5, unit: rad}
  beta1: {role: auxiliary, guess: 0.0, unit: rad}
  alpha2: {role: auxiliary, guess: -0.5, unit: rad}
  beta2: {role: auxiliary, guess: 0.0, unit: rad}
  phi: {role: auxiliary, guess: 0.0, unit: rad}
  s: {role: auxiliary, guess: 0.1, unit: m}
  zL1: {role: auxiliary, guess: 0.0, unit: m}
frames:
  B: {parent: N, transform: 'trans(q1, q2, q3)'}
  crank1: {parent: N, transform: 'trans(0, -b, 0) * rot_z(theta1)'}
  rod1:
    parent: crank1
    transform: trans(r, 0, 0) * rot_z(alpha1 - theta1) * rot_y(-beta1)
  D1_rod: {parent: rod1, transform: 'trans(l, 0, 0)'}
  D1_B: {parent: B, transform: 'trans(0, -e, 0)'}
  crank2: {parent: N, transform: 'trans(0, b, 0) * rot_z(theta2)'}
  rod2:
    parent: crank2
    transform: trans(r, 0, 0) * rot_z(alpha2 - theta2) * rot_y(-beta2)
  D2_rod: {parent: rod2, transform: 'trans(l, 0, 0)'}
  D2_B: {parent: B, transform: 'trans(0, e, 0)'}
  L1: {parent: N, transform: 'trans(0, 0, zL1)'}
  bar1: {parent: L1, transform: rot_z(phi)}
  bar2: {parent: L1, transform: 'trans(0, delta, 0) * rot_z(phi)'}
  L3: {parent: bar1, transform: 'trans(h, 0, 0) * rot_z(-phi)'}
  B_L: {parent: L3, transform: 'trans(s, 0, 0)'}
bodies:
- name: B
  frame: B
  mass: m_B
  com: [0, 0, 0]
  inertia: [0, 0, 0]
- name: crank1
  frame: crank1
  mass: m_crank
  com: [r/2, 0, 0]
  inertia: [0, m_crank*r**2/12, m_crank*r**2/12]
- name: rod1
  frame: rod1
  mass: m_rod
  com: [l/2, 0, 0]
  inertia: [0, l**2*m_rod/12, l**2*m_rod/12]
- name: crank2
  frame: crank2
  mass: m_crank
  com: [r/2, 0, 0]
  inertia: [0, m_crank*r**2/12, m_crank*r**2/12]
- name: rod2
  frame: rod2
  mass: m_rod
  com: [l/2, 0, 0]
  inertia: [0, l**2*m_rod/12, l**2*m_rod/12]
- name: L1
  frame: L1
  mass: m_L1
  com: [0, 0, 0]
  inertia: [0, 0, 0]
- name: bar1
  frame: bar1
  mass: m_bar
  com: [h/2, 0, 0]
  inertia: [0, h**2*m_bar/12, h**2*m_bar/12]
- name: bar2
  frame: bar2
  mass: m_bar
  com: [h/2, 0, 0]
  inertia: [0, h**2*m_bar/12, h**2*m_bar/12]
- name: L3
  frame: L3
  mass: m_L3
  com: [0, 0, 0]
  inertia: [0, 0, 0]
loops:
- {name: S1, a: D1_rod, b: D1_B, components: position}
- {name: S2, a: D2_rod, b: D2_B, components: position}
- {name: L, a: B, b: B_L, components: pose}
loads:
- type: gravity
  vector: [g, 0, 0]
- {type: joint_damper, name: revolute A1, variable: theta1, damping: c_rev}
- {type: joint_damper, name: revolute A2, variable: theta2, damping: c_rev}
- {type: joint_damper, name: hinge L1-bar1, variable: phi, damping: c_rev}
- {type: joint_damper, name: hinge L1-bar2, variable: phi, damping: c_rev}
- {type: joint_damper, name: hinge bar1-L3, variable: phi, damping: c_rev}
- {type: joint_damper, name: hinge bar2-L3, variable: phi, damping: c_rev}
- {type: joint_damper, name: prismatic A-L1, variable: zL1, damping: c_pri}
- {type: joint_damper, name: prismatic L3-B, variable: s, damping: c_pri}
actuators:
- {name: tau1, joint: theta1, unit: N m}
- {name: tau2, joint: theta2, unit: N m}
- {name: tau3, joint: zL1, unit: N}
end_effector: B
trajectories:
  reference:
    duration: 1.0
    motion:
      q1: 3*cos(pi*(12*t**5 - 30*t**4 + 20*t**3))/100 + 8/25
      q2: 2*sin(pi*(12*t**5 - 30*t**4 + 20*t**3))/25
      q3: 1/20 - cos(pi*(12*t**5 - 30*t**4 + 20*t**3))/20
