<!--
  Arm3D, the base model of synbench's agent "arm3d": the 7-DOF human-like arm of the thesis (ch. 2.3, 3;
  ICRA Paper 2). Every number is from the thesis code's real_arm7dof.xml:

  - option: timestep 0.01 s, gravity 9.8 m/s² along -z, 20 solver iterations. With frame_skip 2 (set in
    arm3d.py) an env step is 0.02 s.
  - joints: armature 0.1, stiffness 0, limited; damping 1 (the wrist), class "arm" (the 3 shoulder and 2
    elbow joints) damping 5. Axes and ranges (rad), in kinematic order:
      s_abduction (1,0,0) [-1.57, 0.7];  s_flexion (0,-1,0) [-0.85, 1.57];  s_rotation (0,0,1) [-0.85, 0.85];
      e_flexion (0,-1,0) [-1.5, 1.05];   e_pronation (-1,0,0) [-1.5, 1.57];
      w_abduction (0,0,1) [-0.5, 0.5];   w_flexion (0,-1,0) [-1.05, 1.05].
  - motors on all 7 joints, gear 100 (N·m per unit ctrl), ctrlrange [-1, 1].
  - upper arm: from the shoulder at (-0.15, 0, 0.6), capsule 0.345 m down (radius 0.05), mass 1.978 kg; the
    elbow is 0.36 m below the shoulder. Forearm: capsule 0.225 m along +x (radius 0.035), mass 1.183 kg; the
    wrist is 0.27 m from the elbow. Palm: box of half-sizes 0.045 x 0.04 x 0.01 centred 0.045 m past the
    wrist (0.09 m long), mass 0.445 kg. Arm total 3.606 kg.
  - fingers: 4 fingers of 3 capsules each, 0.09 m past the wrist; their mass comes from their volume
    (density 1000 kg/m³), as in the reference.
  - fingertip: the body 0.02 m back from the finger base, i.e. 0.27 + 0.09 - 0.02 = 0.34 m from the elbow
    at neutral wrist; its site "fingertip" is the tracked point (the reference tracked the body origin).
    Its sphere (radius 0.015, density mass) is drawn a further 0.02 m back, as in the reference.
  - target: a mocap body at the reference's target-site base (0.25, 0.01, 0.30) = target body
    (0.15, 0.01, -0.1) + site offset (0.1, 0, 0.4); the env moves it every step. No mass, no collisions.
  - nothing collides (the reference's geoms all have conaffinity 0).

  The 3- to 6-DOF variants, the torque and mass scales are derived from this file in code (arm3d.py:
  arm3d_spec); nothing else is copied.
-->
<mujoco model="arm3d">
  <compiler angle="radian" inertiafromgeom="auto"/>
  <option timestep="0.01" gravity="0 0 -9.8" iterations="20"/>
  <visual>
    <global offwidth="480" offheight="480"/>
  </visual>
  <default>
    <joint type="hinge" limited="true" damping="1" stiffness="0" armature="0.1"/>
    <geom contype="0" conaffinity="0" friction="1 0.005 0.001" rgba="0.7 0.6 0.55 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1" gear="100"/>
    <default class="arm">
      <joint damping="5"/>
    </default>
    <default class="finger">
      <geom type="capsule"/>
    </default>
  </default>

  <worldbody>
    <light directional="true" pos="0 0 1.5" dir="0 0 -1" diffuse="0.4 0.4 0.4" specular="0.7 0.7 0.7"/>
    <camera name="side" pos="0.15 -1.9 0.3" xyaxes="1 0 0 0 0 1"/>
    <body name="upperarm" pos="-0.15 0 0.6">
      <joint name="s_abduction" class="arm" axis="1 0 0" range="-1.57 0.7"/>
      <joint name="s_flexion" class="arm" axis="0 -1 0" range="-0.85 1.57"/>
      <joint name="s_rotation" class="arm" axis="0 0 1" range="-0.85 0.85"/>
      <geom name="upperarm" type="capsule" fromto="0 0 0 0 0 -0.345" size="0.05" mass="1.978"
            rgba="0.75 0.6 0.5 1"/>
      <body name="forearm" pos="0 0 -0.36">
        <joint name="e_flexion" class="arm" axis="0 -1 0" range="-1.5 1.05"/>
        <joint name="e_pronation" class="arm" axis="-1 0 0" range="-1.5 1.57"/>
        <geom name="forearm" type="capsule" fromto="0 0 0 0.225 0 0" size="0.035" mass="1.183"
              rgba="0.75 0.6 0.5 1"/>
        <body name="palm" pos="0.27 0 0">
          <joint name="w_abduction" axis="0 0 1" range="-0.5 0.5"/>
          <joint name="w_flexion" axis="0 -1 0" range="-1.05 1.05"/>
          <geom name="palm" type="box" size="0.045 0.04 0.01" pos="0.045 0 0" mass="0.445"/>
          <body name="finger" pos="0.09 0 0">
            <geom name="FFP" class="finger" fromto="0 0.024 0 0.03 0.024 0" size="0.008"/>
            <geom name="FFM" class="finger" fromto="0.03 0.024 0 0.06 0.024 -0.01" size="0.0075"/>
            <geom name="FFD" class="finger" fromto="0.06 0.024 -0.01 0.075 0.024 -0.018" size="0.007"/>
            <geom name="MFP" class="finger" fromto="0 -0.008 0 0.03 -0.008 0" size="0.008"/>
            <geom name="MFM" class="finger" fromto="0.03 -0.008 0 0.06 -0.008 -0.01" size="0.0075"/>
            <geom name="MFD" class="finger" fromto="0.06 -0.008 -0.01 0.075 -0.008 -0.018" size="0.007"/>
            <geom name="RFP" class="finger" fromto="0 0.008 0 0.03 0.008 0" size="0.008"/>
            <geom name="RFM" class="finger" fromto="0.03 0.008 0 0.06 0.008 -0.01" size="0.0075"/>
            <geom name="RFD" class="finger" fromto="0.06 0.008 -0.01 0.075 0.008 -0.018" size="0.007"/>
            <geom name="LFP" class="finger" fromto="0 -0.024 0 0.03 -0.024 0" size="0.008"/>
            <geom name="LFM" class="finger" fromto="0.03 -0.024 0 0.06 -0.024 -0.01" size="0.0075"/>
            <geom name="LFD" class="finger" fromto="0.06 -0.024 -0.01 0.075 -0.024 -0.018" size="0.007"/>
            <body name="fingertip" pos="-0.02 0 0">
              <geom name="fingertip" type="sphere" pos="-0.02 0 0" size="0.015" rgba="0.0 0.8 0.6 1"/>
              <site name="fingertip" size="0.008" rgba="0.0 0.8 0.6 1"/>
            </body>
          </body>
        </body>
      </body>
    </body>
    <body name="target" mocap="true" pos="0.25 0.01 0.30">
      <site name="target" type="sphere" size="0.009" rgba="0.9 0.2 0.2 1"/>
    </body>
  </worldbody>

  <actuator>
    <motor name="s_abduction" joint="s_abduction"/>
    <motor name="s_flexion" joint="s_flexion"/>
    <motor name="s_rotation" joint="s_rotation"/>
    <motor name="e_flexion" joint="e_flexion"/>
    <motor name="e_pronation" joint="e_pronation"/>
    <motor name="w_abduction" joint="w_abduction"/>
    <motor name="w_flexion" joint="w_flexion"/>
  </actuator>
</mujoco>
