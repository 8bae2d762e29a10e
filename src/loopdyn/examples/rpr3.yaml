# loopdyn model file (format 1); see docs/model-format.md
loopdyn: 1
name: rpr3
description: planar 3-RPR parallel robot built from joints, vertical plane, 3 dof
parameters:
  Ra: {value: 1.0, unit: m}
  Rp: {value: 0.3, unit: m}
  m_p: {value: 2.0, unit: kg}
  I_p: {value: 0.05, unit: kg m^2}
  m1: {value: 1.0, unit: kg}
  c1: {value: 0.25, unit: m}
  I1: {value: 0.02, unit: kg m^2}
  m2: {value: 0.5, unit: kg}
  c2: {value: 0.2, unit: m}
  I2: {value: 0.01, unit: kg m^2}
  g: {value: 9.81, unit: m/s^2}
coordinates:
  x: {role: end_effector, guess: 0.0, unit: m}
  y: {role: end_effector, guess: 0.0, unit: m}
  phi: {role: end_effector, guess: 0.0, unit: rad}
  theta1: {role: auxiliary, guess: -1.8482, unit: rad}
  rho1: {role: actuator, guess: 0.8392, unit: m}
  theta2: {role: auxiliary, guess: 0.2462, unit: rad}
  rho2: {role: actuator, guess: 0.8392, unit: m}
  theta3: {role: auxiliary, guess: 2.3406, unit: rad}
  rho3: {role: actuator, guess: 0.8392, unit: m}
frames:
  platform: {parent: N, transform: 'trans(x, y, 0) * rot_z(phi)'}
  R1: {parent: N, transform: 'trans(0, Ra, 0) * rot_z(theta1)'}
  P1: {parent: R1, transform: 'trans(rho1, 0, 0)'}
  B1: {parent: platform, transform: 'trans(-Rp*cos(2*pi/9), Rp*sin(2*pi/9), 0)'}
  R2: {parent: N, transform: 'trans(-sqrt(3)*Ra/2, -Ra/2, 0) * rot_z(theta2)'}
  P2: {parent: R2, transform: 'trans(rho2, 0, 0)'}
  B2: {parent: platform, transform: 'trans(-Rp*cos(4*pi/9), -Rp*sin(4*pi/9), 0)'}
  R3: {parent: N, transform: 'trans(sqrt(3)*Ra/2, -Ra/2, 0) * rot_z(theta3)'}
  P3: {parent: R3, transform: 'trans(rho3, 0, 0)'}
  B3: {parent: platform, transform: 'trans(Rp*cos(19*pi/9), Rp*sin(pi/9), 0)'}
bodies:
- name: platform
  frame: platform
  mass: m_p
  com: [0, 0, 0]
  inertia: [I_p/2, I_p/2, I_p]
- name: cylinder1
  frame: R1
  mass: m1
  com: [c1, 0, 0]
  inertia: [0, I1, I1]
- name: piston1
  frame: P1
  mass: m2
  com: [-c2, 0, 0]
  inertia: [0, I2, I2]
- name: cylinder2
  frame: R2
  mass: m1
  com: [c1, 0, 0]
  inertia: [0, I1, I1]
- name: piston2
  frame: P2
  mass: m2
  com: [-c2, 0, 0]
  inertia: [0, I2, I2]
- name: cylinder3
  frame: R3
  mass: m1
  com: [c1, 0, 0]
  inertia: [0, I1, I1]
- name: piston3
  frame: P3
  mass: m2
  com: [-c2, 0, 0]
  inertia: [0, I2, I2]
loops:
- {name: leg1, a: P1, b: B1, joint: revolute, axis: z}
- {name: leg2, a: P2, b: B2, joint: revolute, axis: z}
- {name: leg3, a: P3, b: B3, joint: revolute, axis: z}
loads:
- type: gravity
  vector: [0, -g, 0]
actuators:
- {name: f1, joint: rho1, unit: N}
- {name: f2, joint: rho2, unit: N}
- {name: f3, joint: rho3, unit: N}
end_effector: platform
trajectories:
  wobble:
    duration: 1.0
    motion: {x: 0.05*sin(2*pi*t), y: 0.03 - 0.03*cos(2*pi*t), phi: 0.2*sin(2*pi*t)}
