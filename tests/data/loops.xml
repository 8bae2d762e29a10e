<mujoco model="loops">
  <!-- Closures as MuJoCo writes them: a four-bar closed by a connect (anchor on body1, the second
       measured at qpos0), a free body welded to a two-link chain at their relative pose at qpos0,
       and a joint equality coupling the chain's first hinge to the crank (q_b1 = 0.5 (q_a1 - ref));
       two degrees of freedom (the crank and the chain's second hinge). -->
  <compiler angle="radian"/>
  <worldbody>
    <body name="link1">
      <joint name="a1" type="hinge" axis="0 0 1" ref="0.9"/>
      <inertial pos="0.1 0 0" mass="0.3" diaginertia="0.0001 0.001 0.001"/>
      <body name="link2" pos="0.2 0 0" euler="0 0 -1.4">
        <joint name="a2" type="hinge" axis="0 0 1"/>
        <inertial pos="0.12 0 0" mass="0.4" diaginertia="0.0001 0.002 0.002"/>
      </body>
    </body>
    <body name="link3" pos="0.35 0 0" euler="0 0 1.8">
      <joint name="a3" type="hinge" axis="0 0 1"/>
      <inertial pos="0.1 0 0" mass="0.3" diaginertia="0.0001 0.001 0.001"/>
    </body>
    <body name="link5" pos="0 0.5 0">
      <joint name="b1" type="hinge" axis="0 1 0"/>
      <inertial pos="0.1 0 0" mass="0.5" diaginertia="0.0002 0.002 0.002"/>
      <body name="link6" pos="0.25 0 0" euler="0 0.4 0">
        <joint name="b2" type="hinge" axis="0 1 0"/>
        <inertial pos="0.1 0 0" mass="0.5" diaginertia="0.0002 0.002 0.002"/>
      </body>
    </body>
    <body name="float" pos="0.55 0.45 0.05" euler="0.1 0.2 0.3">
      <freejoint name="float"/>
      <inertial pos="-0.05 0 0.01" quat="0.9 0.1 0.2 0.3" mass="0.6" diaginertia="0.001 0.002 0.0025"/>
    </body>
  </worldbody>
  <equality>
    <connect name="four_bar" body1="link2" body2="link3" anchor="0.3 0 0"/>
    <weld name="weld" body1="link6" body2="float"/>
    <joint name="coupling" joint1="b1" joint2="a1" polycoef="0 0.5 0 0 0"/>
  </equality>
</mujoco>
