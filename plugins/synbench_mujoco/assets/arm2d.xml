<!--
  Arm2D, the base model of synbench's agent "arm2d": the 2-DOF vertical arm of the thesis (ICRA Paper 2).
  Every number is from the thesis code's vertical_arm.xml:

  - option: timestep 0.01 s, integrator RK4, gravity 9.81 m/s² along -z. With frame_skip 2 (set in
    arm2d.py) an env step is 0.02 s.
  - the arm hangs in the x-z plane from the shoulder pivot at (0, 0.01, -0.005); every hinge turns about y.
  - joints: armature 1, stiffness 0, limited. Class "shoulder": damping 1, range [-2, 0.5] rad, motor gear 30.
    Class "elbow": damping 0, range [-2, 0] rad, motor gear 25. Motors: ctrlrange [-1, 1].
  - upper arm: capsule 0.11 m (radius 0.01), mass 2 kg; forearm: capsule 0.10 m, mass 1 kg, from the elbow
    0.11 m below the shoulder; fingertip: sphere (radius 0.01) of mass 0.33 kg, 0.11 m below the elbow.
  - target: drawn at its base position (0.15, 0.01, -0.10); a mocap body, so the env moves it every step
    (the reference wrote the site position by hand). It has no mass and collides with nothing.
  - nothing collides (geom contype and conaffinity 0), as in the reference.

  The 4-, 6- and 8-DOF variants are derived from this file in code (arm2d.py: arm2d_spec), by splitting the
  upper arm and the forearm into equal links; nothing else is copied.
-->
<mujoco model="arm2d">
  <compiler angle="radian" inertiafromgeom="auto"/>
  <option timestep="0.01" integrator="RK4" gravity="0 0 -9.81"/>
  <visual>
    <global offwidth="480" offheight="480"/>
  </visual>
  <default>
    <joint type="hinge" axis="0 1 0" armature="1" damping="1" stiffness="0" limited="true"/>
    <geom contype="0" conaffinity="0" friction="1 0.1 0.1" rgba="0.0 0.4 0.6 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1"/>
    <default class="shoulder">
      <joint damping="1" range="-2 0.5"/>
      <geom type="capsule" size="0.01"/>
      <motor gear="30"/>
    </default>
    <default class="elbow">
      <joint damping="0" range="-2 0"/>
      <geom type="capsule" size="0.01"/>
      <motor gear="25"/>
    </default>
  </default>

  <worldbody>
    <light directional="true" pos="0 -1 1" dir="0 1 -1" diffuse="0.7 0.7 0.7"/>
    <camera name="side" pos="0.1 -0.8 -0.08" xyaxes="1 0 0 0 0 1"/>
    <geom name="root" type="cylinder" fromto="0 0 0 0 0.02 0" size="0.011" rgba="0.9 0.4 0.6 1"/>
    <body name="shoulder" pos="0 0.01 -0.005">
      <joint name="shoulder" class="shoulder"/>
      <geom name="shoulder" class="shoulder" fromto="0 0 0 0 0 -0.11" mass="2"/>
      <body name="elbow" pos="0 0 -0.11">
        <joint name="elbow" class="elbow"/>
        <geom name="elbow" class="elbow" fromto="0 0 0 0 0 -0.10" mass="1"/>
        <body name="fingertip" pos="0 0 -0.11">
          <geom name="fingertip" type="sphere" size="0.01" mass="0.33" rgba="0.0 0.8 0.6 1"/>
          <site name="fingertip" size="0.005" rgba="0.0 0.8 0.6 1"/>
        </body>
      </body>
    </body>
    <body name="target" mocap="true" pos="0.15 0.01 -0.10">
      <site name="target" type="sphere" size="0.009" rgba="0.9 0.2 0.2 1"/>
    </body>
  </worldbody>

  <actuator>
    <motor name="shoulder" class="shoulder" joint="shoulder"/>
    <motor name="elbow" class="elbow" joint="elbow"/>
  </actuator>
</mujoco>
