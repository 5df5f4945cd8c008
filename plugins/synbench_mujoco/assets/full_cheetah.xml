<!-- synbench_mujoco: FullCheetah model (thesis Paper 1 and 3).

    Written from the thesis code's numbers (the reference's assets/full_cheetah.xml in
    JiazhengChai/synergy_analysis) and §4.1 (the per-leg joint table, shared with HalfCheetah):

    - planar, like HalfCheetah: root joints rootx (slide), rootz (slide), rooty (hinge); 12 actuated hinges,
      all about y;
    - timestep 0.01 s (with frame_skip 5 in the env: dt 0.05 s); settotalmass 14 kg (masses from the geoms,
      rescaled to 14 kg in total); gravity -9.81;
    - defaults as HalfCheetah: joint armature .1, damping .01, stiffness 8, limited; geom friction .4 .1 .1;
      motor ctrlrange [-1, 1];
    - torso: box, half sizes 0.6 x 0.2 x 0.05 m; head: sphere r .146 m at (.55, 0, .15); tail: capsule
      r .046, half-length .05 at (-.55, 0, .1), tilted -.87 rad; ears: two boxes .025 x .025 x .03 at
      (.55, +-.07, .29);
    - legs (L at y = +0.1, R at y = -0.1): back thighs at x = -0.5, front thighs at x = +0.45; the leg
      geometry below each hip is HalfCheetah's;
    - joints per side (range rad, stiffness N m/rad, damping N m s/rad) and motor gears (N m per unit ctrl):
        bthigh [-.52, 1.05] 240 6   gear 120
        bshin  [-.785, .785] 180 4.5 gear 90
        bfoot  [-.4, .785]  120 3   gear 60
        fthigh [-1, .7]     180 4.5 gear 120
        fshin  [-1.2, .87]  120 3   gear 60
        ffoot  [-.5, .5]    60  1.5 gear 30
    - actuator order: bthighL, bshinL, bfootL, fthighL, fshinL, ffootL, then the same for R.

    Variants (FullCheetahHeavy's explicit geom masses, gears and floor friction, §4.3; the damping presets
    and stiffness scale) are derived in code with mujoco.MjSpec (synbench_mujoco.fullcheetah); do not edit
    this file to make a variant.
-->
<mujoco model="full_cheetah">
  <compiler angle="radian" coordinate="local" inertiafromgeom="true" settotalmass="14"/>
  <default>
    <joint armature=".1" damping=".01" limited="true" solimplimit="0 .8 .03" solreflimit=".02 1" stiffness="8"/>
    <geom conaffinity="0" condim="3" contype="1" friction=".4 .1 .1" rgba="0.8 0.6 .4 1" solimp="0.0 0.8 0.01" solref="0.02 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1"/>
  </default>
  <size nstack="300000" nuser_geom="1"/>
  <option gravity="0 0 -9.81" timestep="0.01"/>
  <asset>
    <texture builtin="gradient" height="100" rgb1="1 1 1" rgb2="0 0 0" type="skybox" width="100"/>
    <texture builtin="flat" height="1278" mark="cross" markrgb="1 1 1" name="texgeom" random="0.01" rgb1="0.8 0.6 0.4" rgb2="0.8 0.6 0.4" type="cube" width="127"/>
    <texture builtin="checker" height="100" name="texplane" rgb1="0 0 0" rgb2="0.8 0.8 0.8" type="2d" width="100"/>
    <material name="MatPlane" reflectance="0.5" shininess="1" specular="1" texrepeat="60 60" texture="texplane"/>
    <material name="geom" texture="texgeom" texuniform="true"/>
  </asset>
  <worldbody>
    <geom conaffinity="1" condim="3" material="MatPlane" name="floor" pos="0 0 0" rgba="0.8 0.9 0.8 1" size="400 400 400" type="plane"/>
    <body name="torso" pos="0 0 .7">
      <light cutoff="100" diffuse="1 1 1" dir="-0 0.1 -1.3" directional="true" exponent="1" pos="0 0 1.3" specular=".1 .1 .1"/>
      <camera name="track" mode="trackcom" pos="0 -3 0.3" xyaxes="1 0 0 0 0 1"/>
      <joint armature="0" axis="1 0 0" damping="0" limited="false" name="rootx" pos="0 0 0" stiffness="0" type="slide"/>
      <joint armature="0" axis="0 0 1" damping="0" limited="false" name="rootz" pos="0 0 0" stiffness="0" type="slide"/>
      <joint armature="0" axis="0 1 0" damping="0" limited="false" name="rooty" pos="0 0 0" stiffness="0" type="hinge"/>
      <geom name="torso" size="0.6 0.2 0.05" type="box"/>
      <geom axisangle="0 1 0 .87" name="head" pos=".55 0 .15" size="0.146" type="sphere"/>
      <geom axisangle="0 1 0 -.87" name="tail" pos="-.55 0 .1" size="0.046 .05" type="capsule"/>
      <geom name="earL" pos=".55 0.07 .29" size="0.025 0.025 0.03" type="box"/>
      <geom name="earR" pos=".55 -0.07 .29" size="0.025 0.025 0.03" type="box"/>
      <body name="bthighL" pos="-.5 0.1 0">
        <joint axis="0 1 0" damping="6" name="bthighL" pos="0 0 0" range="-.52 1.05" stiffness="240" type="hinge"/>
        <geom axisangle="0 1 0 -3.8" name="bthighL" pos=".1 0 -.13" size="0.046 .145" type="capsule"/>
        <body name="bshinL" pos=".16 0 -.25">
          <joint axis="0 1 0" damping="4.5" name="bshinL" pos="0 0 0" range="-.785 .785" stiffness="180" type="hinge"/>
          <geom axisangle="0 1 0 -2.03" name="bshinL" pos="-.14 0 -.07" rgba="0.9 0.6 0.6 1" size="0.046 .15" type="capsule"/>
          <body name="bfootL" pos="-.28 0 -.14">
            <joint axis="0 1 0" damping="3" name="bfootL" pos="0 0 0" range="-.4 .785" stiffness="120" type="hinge"/>
            <geom axisangle="0 1 0 -.27" name="bfootL" pos=".03 0 -.097" rgba="0.9 0.6 0.6 1" size="0.046 .094" type="capsule"/>
          </body>
        </body>
      </body>
      <body name="fthighL" pos=".45 0.1 0">
        <joint axis="0 1 0" damping="4.5" name="fthighL" pos="0 0 0" range="-1 .7" stiffness="180" type="hinge"/>
        <geom axisangle="0 1 0 .52" name="fthighL" pos="-.07 0 -.12" size="0.046 .133" type="capsule"/>
        <body name="fshinL" pos="-.14 0 -.24">
          <joint axis="0 1 0" damping="3" name="fshinL" pos="0 0 0" range="-1.2 .87" stiffness="120" type="hinge"/>
          <geom axisangle="0 1 0 -.6" name="fshinL" pos=".065 0 -.09" rgba="0.9 0.6 0.6 1" size="0.046 .106" type="capsule"/>
          <body name="ffootL" pos=".13 0 -.18">
            <joint axis="0 1 0" damping="1.5" name="ffootL" pos="0 0 0" range="-.5 .5" stiffness="60" type="hinge"/>
            <geom axisangle="0 1 0 -.6" name="ffootL" pos=".045 0 -.07" rgba="0.9 0.6 0.6 1" size="0.046 .07" type="capsule"/>
          </body>
        </body>
      </body>
      <body name="bthighR" pos="-.5 -0.1 0">
        <joint axis="0 1 0" damping="6" name="bthighR" pos="0 0 0" range="-.52 1.05" stiffness="240" type="hinge"/>
        <geom axisangle="0 1 0 -3.8" name="bthighR" pos=".1 0 -.13" rgba="1 0 0 1" size="0.046 .145" type="capsule"/>
        <body name="bshinR" pos=".16 0 -.25">
          <joint axis="0 1 0" damping="4.5" name="bshinR" pos="0 0 0" range="-.785 .785" stiffness="180" type="hinge"/>
          <geom axisangle="0 1 0 -2.03" name="bshinR" pos="-.14 0 -.07" rgba="1 0 0 1" size="0.046 .15" type="capsule"/>
          <body name="bfootR" pos="-.28 0 -.14">
            <joint axis="0 1 0" damping="3" name="bfootR" pos="0 0 0" range="-.4 .785" stiffness="120" type="hinge"/>
            <geom axisangle="0 1 0 -.27" name="bfootR" pos=".03 0 -.097" rgba="1 0 0 1" size="0.046 .094" type="capsule"/>
          </body>
        </body>
      </body>
      <body name="fthighR" pos=".45 -0.1 0">
        <joint axis="0 1 0" damping="4.5" name="fthighR" pos="0 0 0" range="-1 .7" stiffness="180" type="hinge"/>
        <geom axisangle="0 1 0 .52" name="fthighR" pos="-.07 0 -.12" rgba="1 0 0 1" size="0.046 .133" type="capsule"/>
        <body name="fshinR" pos="-.14 0 -.24">
          <joint axis="0 1 0" damping="3" name="fshinR" pos="0 0 0" range="-1.2 .87" stiffness="120" type="hinge"/>
          <geom axisangle="0 1 0 -.6" name="fshinR" pos=".065 0 -.09" rgba="1 0 0 1" size="0.046 .106" type="capsule"/>
          <body name="ffootR" pos=".13 0 -.18">
            <joint axis="0 1 0" damping="1.5" name="ffootR" pos="0 0 0" range="-.5 .5" stiffness="60" type="hinge"/>
            <geom axisangle="0 1 0 -.6" name="ffootR" pos=".045 0 -.07" rgba="1 0 0 1" size="0.046 .07" type="capsule"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor gear="120" joint="bthighL" name="bthighL"/>
    <motor gear="90" joint="bshinL" name="bshinL"/>
    <motor gear="60" joint="bfootL" name="bfootL"/>
    <motor gear="120" joint="fthighL" name="fthighL"/>
    <motor gear="60" joint="fshinL" name="fshinL"/>
    <motor gear="30" joint="ffootL" name="ffootL"/>
    <motor gear="120" joint="bthighR" name="bthighR"/>
    <motor gear="90" joint="bshinR" name="bshinR"/>
    <motor gear="60" joint="bfootR" name="bfootR"/>
    <motor gear="120" joint="fthighR" name="fthighR"/>
    <motor gear="60" joint="fshinR" name="fshinR"/>
    <motor gear="30" joint="ffootR" name="ffootR"/>
  </actuator>
</mujoco>
