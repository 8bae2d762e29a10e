# loopdyn model file (format 1); see docs/model-format.md
loopdyn: 1
name: stewart_gough
description: 6-UPS Stewart-Gough platform built from joints, 6 dof
parameters:
  Rb: {value: 0.5, unit: m}
  Rp: {value: 0.3, unit: m}
  m_p: {value: 10.0, unit: kg}
  I_p: {value: 0.3, unit: kg m^2}
  m_c: {value: 1.5, unit: kg}
  l_c: {value: 0.2, unit: m}
  m_r: {value: 0.8, unit: kg}
  l_r: {value: 0.2, unit: m}
  g: {value: 9.81, unit: m/s^2}
coordinates:
  x: {role: end_effector, guess: 0.0, unit: m}
  y: {role: end_effector, guess: 0.0, unit: m}
  z: {role: end_effector, guess: 0.6, unit: m}
  alpha: {role: end_effector, guess: 0.0, unit: rad}
  beta: {role: end_effector, guess: 0.0, unit: rad}
  gamma: {role: end_effector, guess: 0.0, unit: rad}
  U1_1: {role: auxiliary, guess: 0.0, unit: rad}
  U1_2: {role: auxiliary, guess: 0.0, unit: rad}
  d1: {role: actuator, guess: 0.6636, unit: m}
  U2_1: {role: auxiliary, guess: 0.0, unit: rad}
  U2_2: {role: auxiliary, guess: 0.0, unit: rad}
  d2: {role: actuator, guess: 0.6636, unit: m}
  U3_1: {role: auxiliary, guess: 0.0, unit: rad}
  U3_2: {role: auxiliary, guess: 0.0, unit: rad}
  d3: {role: actuator, guess: 0.6636, unit: m}
  U4_1: {role: auxiliary, guess: 0.0, unit: rad}
  U4_2: {role: auxiliary, guess: 0.0, unit: rad}
  d4: {role: actuator, guess: 0.6636, unit: m}
  U5_1: {role: auxiliary, guess: 0.0, unit: rad}
  U5_2: {role: auxiliary, guess: 0.0, unit: rad}
  d5: {role: actuator, guess: 0.6636, unit: m}
  U6_1: {role: auxiliary, guess: 0.0, unit: rad}
  U6_2: {role: auxiliary, guess: 0.0, unit: rad}
  d6: {role: actuator, guess: 0.6636, unit: m}
frames:
  platform:
    parent: N
    transform: trans(x, y, z) * rot_z(alpha) * rot_y(beta) * rot_x(gamma)
  U1:
    parent: N
    transform: trans(Rb*(sqrt(2)/4 + sqrt(6)/4), Rb*(-sqrt(2)/4 + sqrt(6)/4), 0) * rot_z(pi/12) * rot_x(U1_1) *
      rot_y(U1_2)
  P1: {parent: U1, transform: 'trans(0, 0, d1)'}
  S1: {parent: platform, transform: 'trans(sqrt(2)*Rp/2, sqrt(2)*Rp/2, 0) * rot_z(pi/4)'}
  U2:
    parent: N
    transform: trans(Rb*(-sqrt(6)/4 + sqrt(2)/4), Rb*(sqrt(2)/4 + sqrt(6)/4), 0) * rot_z(7*pi/12) * rot_x(U2_1)
      * rot_y(U2_2)
  P2: {parent: U2, transform: 'trans(0, 0, d2)'}
  S2:
    parent: platform
    transform: trans(Rp*(-sqrt(2)/4 + sqrt(6)/4), Rp*(sqrt(2)/4 + sqrt(6)/4), 0) * rot_z(5*pi/12)
  U3:
    parent: N
    transform: trans(-sqrt(2)*Rb/2, sqrt(2)*Rb/2, 0) * rot_z(3*pi/4) * rot_x(U3_1) * rot_y(U3_2)
  P3: {parent: U3, transform: 'trans(0, 0, d3)'}
  S3:
    parent: platform
    transform: trans(Rp*(-sqrt(6)/4 - sqrt(2)/4), Rp*(-sqrt(2)/4 + sqrt(6)/4), 0) * rot_z(11*pi/12)
  U4:
    parent: N
    transform: trans(-sqrt(2)*Rb/2, -sqrt(2)*Rb/2, 0) * rot_z(5*pi/4) * rot_x(U4_1) * rot_y(U4_2)
  P4: {parent: U4, transform: 'trans(0, 0, d4)'}
  S4:
    parent: platform
    transform: trans(Rp*(-sqrt(6)/4 - sqrt(2)/4), Rp*(-sqrt(6)/4 + sqrt(2)/4), 0) * rot_z(13*pi/12)
  U5:
    parent: N
    transform: trans(Rb*(-sqrt(6)/4 + sqrt(2)/4), Rb*(-sqrt(6)/4 - sqrt(2)/4), 0) * rot_z(17*pi/12) * rot_x(U5_1)
      * rot_y(U5_2)
  P5: {parent: U5, transform: 'trans(0, 0, d5)'}
  S5:
    parent: platform
    transform: trans(Rp*(-sqrt(2)/4 + sqrt(6)/4), Rp*(-sqrt(6)/4 - sqrt(2)/4), 0) * rot_z(19*pi/12)
  U6:
    parent: N
    transform: trans(Rb*(sqrt(2)/4 + sqrt(6)/4), Rb*(-sqrt(6)/4 + sqrt(2)/4), 0) * rot_z(23*pi/12) * rot_x(U6_1)
      * rot_y(U6_2)
  P6: {parent: U6, transform: 'trans(0, 0, d6)'}
  S6:
    parent: platform
    transform: trans(sqrt(2)*Rp/2, -sqrt(2)*Rp/2, 0) * rot_z(7*pi/4)
bodies:
- name: platform
  frame: platform
  mass: m_p
  com: [0, 0, 0]
  inertia: [I_p/2, I_p/2, I_p]
- name: cylinder1
  frame: U1
  mass: m_c
  com: [0, 0, l_c]
  inertia: [l_c**2*m_c/3, l_c**2*m_c/3, 0]
- name: rod1
  frame: P1
  mass: m_r
  com: [0, 0, -l_r]
  inertia: [l_r**2*m_r/3, l_r**2*m_r/3, 0]
- name: cylinder2
  frame: U2
  mass: m_c
  com: [0, 0, l_c]
  inertia: [l_c**2*m_c/3, l_c**2*m_c/3, 0]
- name: rod2
  frame: P2
  mass: m_r
  com: [0, 0, -l_r]
  inertia: [l_r**2*m_r/3, l_r**2*m_r/3, 0]
- name: cylinder3
  frame: U3
  mass: m_c
  com: [0, 0, l_c]
  inertia: [l_c**2*m_c/3, l_c**2*m_c/3, 0]
- name: rod3
  frame: P3
  mass: m_r
  com: [0, 0, -l_r]
  inertia: [l_r**2*m_r/3, l_r**2*m_r/3, 0]
- name: cylinder4
  frame: U4
  mass: m_c
  com: [0, 0, l_c]
  inertia: [l_c**2*m_c/3, l_c**2*m_c/3, 0]
- name: rod4
  frame: P4
  mass: m_r
  com: [0, 0, -l_r]
  inertia: [l_r**2*m_r/3, l_r**2*m_r/3, 0]
- name: cylinder5
  frame: U5
  mass: m_c
  com: [0, 0, l_c]
  inertia: [l_c**2*m_c/3, l_c**2*m_c/3, 0]
- name: rod5
  frame: P5
  mass: m_r
  com: [0, 0, -l_r]
  inertia: [l_r**2*m_r/3, l_r**2*m_r/3, 0]
- name: cylinder6
  frame: U6
  mass: m_c
  com: [0, 0, l_c]
  inertia: [l_c**2*m_c/3, l_c**2*m_c/3, 0]
- name: rod6
  frame: P6
  mass: m_r
  com: [0, 0, -l_r]
  inertia: [l_r**2*m_r/3, l_r**2*m_r/3, 0]
loops:
- {name: leg1, a: P1, b: S1, joint: spherical}
- {name: leg2, a: P2, b: S2, joint: spherical}
- {name: leg3, a: P3, b: S3, joint: spherical}
- {name: leg4, a: P4, b: S4, joint: spherical}
- {name: leg5, a: P5, b: S5, joint: spherical}
- {name: leg6, a: P6, b: S6, joint: spherical}
loads:
- type: gravity
  vector: [0, 0, -g]
actuators:
- {name: f1, joint: d1, unit: N}
- {name: f2, joint: d2, unit: N}
- {name: f3, joint: d3, unit: N}
- {name: f4, joint: d4, unit: N}
- {name: f5, joint: d5, unit: N}
- {name: f6, joint: d6, unit: N}
end_effector: platform
trajectories:
  heave_roll:
    duration: 1.0
    motion:
      x: 0.05*sin(2*pi*t)
      y: 0
      z: 0.05*sin(4*pi*t) + 0.6
      alpha: 0
      beta: 0
      gamma: 0.1*sin(2*pi*t)
