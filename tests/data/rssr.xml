<mujoco model="rssr">
  <option gravity="0 0 -9.81"/>
  <worldbody>
   <body name="base">
    <body name="crank" pos="0 0 0.1" euler="0 0 20">
      <joint name="crank" type="hinge" axis="0 0 1" damping="0.3" armature="0.02"/>
      <inertial pos="0.05 0.01 0" mass="1.2" fullinertia="0.001 0.002 0.0025 0.0001 0 -0.0002"/>
      <body name="rod" pos="0.1 0 0" euler="10 -20 30">
        <joint name="rod" type="ball"/><geom type="sphere" size="0.01"/>
        <inertial pos="0.15 0 0.01" mass="0.7" diaginertia="0.0001 0.005 0.005"/>
      </body>
    </body>
    <body name="rocker" pos="0.25 0.1 0.0">
      <geom type="sphere" size="0.01"/>
      <joint name="rocker" type="hinge" axis="1 0 0" damping="0.1"/>
      <inertial pos="0 0.05 0.1" mass="0.9" diaginertia="0.003 0.003 0.001"/>
    </body>
     </body>
  </worldbody>
  <equality>
    <connect body1="rod" body2="rocker" anchor="0.3 0 0"/>
  </equality>
</mujoco>
