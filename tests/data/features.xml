<mujoco model="features">
  <!-- A tree that exercises what from_mujoco translates: a free root body, a body with three
       joints at anchors (a hinge about a skew axis with a reference angle, a spring about its
       springref, damping and a rotor; a slide; a hinge), a ball with damping, inertials turned
       by iquat or given in full, a motor with a gear, a tilted gravity. -->
  <compiler angle="radian"/>
  <option gravity="0.5 -1.2 -9.81"/>
  <worldbody>
    <body name="torso" pos="0.1 -0.2 0.8" quat="0.95 0.1 -0.2 0.15">
      <freejoint name="root"/>
      <inertial pos="0.01 0.02 -0.03" quat="0.9 0.2 0.3 0.1" mass="3.2" diaginertia="0.05 0.06 0.08"/>
      <body name="upper" pos="0.1 0 -0.05" euler="0.1 0.2 0.3">
        <joint name="turn" type="hinge" axis="0.3 0.4 0.866" pos="0.02 0 0" ref="0.2" stiffness="5"
               springref="0.1" damping="0.2" armature="0.01"/>
        <joint name="reach" type="slide" axis="1 0 0" pos="0 0.01 0" damping="0.3" stiffness="10" springref="0.05"/>
        <joint name="tilt" type="hinge" axis="0 1 0" pos="0 0 0.03" armature="0.02"/>
        <inertial pos="0.05 0.01 0" quat="0.9 0.1 0.3 0.2" mass="1.1" diaginertia="0.002 0.003 0.004"/>
        <body name="lower" pos="0.2 0 0" quat="0.8 0 0.6 0">
          <joint name="wrist" type="ball" pos="0.01 0 0" damping="0.05"/>
          <inertial pos="0.1 0 0.01" mass="0.4" fullinertia="0.0005 0.002 0.0021 0.0001 0 0.00002"/>
        </body>
      </body>
      <body name="tail" pos="-0.15 0 0">
        <joint name="wag" type="hinge" axis="0 0 -1" damping="0.1"/>
        <inertial pos="-0.05 0 0" mass="0.3" diaginertia="0.0001 0.0003 0.0003"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="wag_motor" joint="wag" gear="12"/>
    <motor name="tilt_motor" joint="tilt" gear="3"/>
  </actuator>
</mujoco>
