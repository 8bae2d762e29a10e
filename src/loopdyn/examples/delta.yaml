# loopdyn model file (format 1); see docs/model-format.md
loopdyn: 1
name: delta
description: 3-RSS Delta robot (benchmark mechanism)
parameters:
  R: {value: 0.2, unit: m}
  r: {value: 0.05, unit: m}
  La: {value: 0.25, unit: m}
  Lr: {value: 0.6, unit: m}
  m_arm: {value: 0.3, unit: kg}
  m_rod: {value: 0.1, unit: kg}
  m_p: {value: 0.2, unit: kg}
  g: {value: 9.81, unit: m/s^2}
coordinates:
  x: {role: end_effector, guess: 0.0, unit: m}
  y: {role: end_effector, guess: 0.0, unit: m}
  z: {role: end_effector, guess: -0.531, unit: m}
  theta1: {role: actuator, guess: 0.3, unit: rad}
  theta2: {role: actuator, guess: 0.3, unit: rad}
  theta3: {role: actuator, guess: 0.3, unit: rad}
  a1: {role: auxiliary, guess: 3.141592653589793, unit: rad}
  a2: {role: auxiliary, guess: 3.141592653589793, unit: rad}
  a3: {role: auxiliary, guess: 3.141592653589793, unit: rad}
  b1: {role: auxiliary, guess: 0.8657, unit: rad}
  b2: {role: auxiliary, guess: 0.8657, unit: rad}
  b3: {role: auxiliary, guess: 0.8657, unit: rad}
frames:
  platform: {parent: N, transform: 'trans(x, y, z)'}
  arm1: {parent: N, transform: 'trans(R, 0, 0) * rot_y(theta1)'}
  rod1:
    parent: arm1
    transform: trans(La, 0, 0) * rot_y(-theta1) * rot_z(a1) * rot_y(b1)
  rod1_end: {parent: rod1, transform: 'trans(Lr, 0, 0)'}
  attach1: {parent: platform, transform: 'trans(r, 0, 0)'}
  arm2:
    parent: N
    transform: trans(-R/2, sqrt(3)*R/2, 0) * rot_z(2*pi/3) * rot_y(theta2)
  rod2:
    parent: arm2
    transform: trans(La, 0, 0) * rot_y(-theta2) * rot_z(a2) * rot_y(b2)
  rod2_end: {parent: rod2, transform: 'trans(Lr, 0, 0)'}
  attach2: {parent: platform, transform: 'trans(-r/2, sqrt(3)*r/2, 0) * rot_z(2*pi/3)'}
  arm3:
    parent: N
    transform: trans(-R/2, -sqrt(3)*R/2, 0) * rot_z(4*pi/3) * rot_y(theta3)
  rod3:
    parent: arm3
    transform: trans(La, 0, 0) * rot_y(-theta3) * rot_z(a3) * rot_y(b3)
  rod3_end: {parent: rod3, transform: 'trans(Lr, 0, 0)'}
  attach3: {parent: platform, transform: 'trans(-r/2, -sqrt(3)*r/2, 0) * rot_z(4*pi/3)'}
bodies:
- name: platform
  frame: platform
  mass: m_p
  com: [0, 0, 0]
  inertia: [0, 0, 0]
- name: arm1
  frame: arm1
  mass: m_arm
  com: [La/2, 0, 0]
  inertia: [0, La**2*m_arm/12, La**2*m_arm/12]
- name: rod1
  frame: rod1
  mass: m_rod
  com: [Lr/2, 0, 0]
  inertia: [0, Lr**2*m_rod/12, Lr**2*m_rod/12]
- name: arm2
  frame: arm2
  mass: m_arm
  com: [La/2, 0, 0]
  inertia: [0, La**2*m_arm/12, La**2*m_arm/12]
- name: rod2
  frame: rod2
  mass: m_rod
  com: [Lr/2, 0, 0]
  inertia: [0, Lr**2*m_rod/12, Lr**2*m_rod/12]
- name: arm3
  frame: arm3
  mass: m_arm
  com: [La/2, 0, 0]
  inertia: [0, La**2*m_arm/12, La**2*m_arm/12]
- name: rod3
  frame: rod3
  mass: m_rod
  com: [Lr/2, 0, 0]
  inertia: [0, Lr**2*m_rod/12, Lr**2*m_rod/12]
loops:
- {name: leg1, a: rod1_end, b: attach1, components: position}
- {name: leg2, a: rod2_end, b: attach2, components: position}
- {name: leg3, a: rod3_end, b: attach3, components: position}
loads:
- type: gravity
  vector: [0, 0, -g]
actuators:
- {name: tau1, joint: theta1, unit: N m}
- {name: tau2, joint: theta2, unit: N m}
- {name: tau3, joint: theta3, unit: N m}
end_effector: platform
trajectories:
  circle:
    duration: 1.0
    motion:
      x: 0.05*sin(2*pi*t)
      y: 0.05 - 0.05*cos(2*pi*t)
      z: 0.02*sin(4*pi*t) - 0.531
