<!--
  The virtual lab of imubench: an L-frame on a tripod head, after Sessa et al. (Fig. 1-2).

  World frame "vicon_world": z up, origin on the floor under the tripod (the Vicon
  calibration frame). The L-frame body "lframe" turns about the tripod head at
  (0, 0, 1.2) m through three hinges declared in the order yaw (z), pitch (y), roll (x),
  so its orientation is R = Rz(yaw) Ry(pitch) Rx(roll), the ZYX convention of
  imubench.core.rotations. L-frame coordinates (metres): origin at the rotation centre,
  x along the long arm, y along the short arm, z up out of the frame's plane.

  Markers (sites, centres of 14 mm spheres): V0 at the corner, V3 on the x arm, V2 on the
  y arm, V1 off the arms. The corner sits 5 cm off the rotation centre, so no marker and
  no sensor lies on a rotation axis.

  The devices are bodies welded to the L-frame (no joint), each with its housing geom and a
  sensor site at the housing's centre: "wb3" (WB-3, 27 x 23 x 11 mm, about 10 g: assumed)
  and "ic3" (InertiaCube3, 26.2 x 39.2 x 14.8 mm, 17 g: Table II), both on the frame's top
  face, off the rotation centre. The sites carry the L-frame's axes (the device's own
  mounting rotation is applied by the device model). Each site has a gyro, accelerometer,
  magnetometer and framequat sensor. The magnetic field (microtesla, world frame) is set
  per trial in m.opt.magnetic. Masses and inertias do not affect kinematic playback.
-->
<mujoco model="lframe_tripod">
  <!-- kinematic playback needs no contacts: disabling them spares collision detection -->
  <option timestep="0.001" gravity="0 0 -9.81" magnetic="0 20 -40">
    <flag contact="disable"/>
  </option>
  <worldbody>
    <body name="tripod" pos="0 0 0">
      <geom name="tripod_leg_1" type="capsule" fromto="0 0 0.9  0.45 0 0" size="0.01" rgba="0.3 0.3 0.3 1"/>
      <geom name="tripod_leg_2" type="capsule" fromto="0 0 0.9  -0.225 0.39 0" size="0.01" rgba="0.3 0.3 0.3 1"/>
      <geom name="tripod_leg_3" type="capsule" fromto="0 0 0.9  -0.225 -0.39 0" size="0.01" rgba="0.3 0.3 0.3 1"/>
      <geom name="tripod_mast" type="cylinder" fromto="0 0 0.9  0 0 1.17" size="0.015" rgba="0.3 0.3 0.3 1"/>
      <geom name="pivot" type="sphere" pos="0 0 1.2" size="0.02" rgba="0.2 0.2 0.2 1"/>
      <site name="pivot" pos="0 0 1.2" size="0.005"/>
    </body>
    <body name="lframe" pos="0 0 1.2">
      <joint name="yaw" type="hinge" axis="0 0 1"/>
      <joint name="pitch" type="hinge" axis="0 1 0"/>
      <joint name="roll" type="hinge" axis="1 0 0"/>
      <inertial pos="0.1 0.06 0" mass="0.5" diaginertia="0.004 0.006 0.009"/>
      <geom name="arm_x" type="box" pos="0.175 -0.05 0" size="0.225 0.012 0.006" rgba="0.8 0.8 0.8 1"/>
      <geom name="arm_y" type="box" pos="-0.05 0.1 0" size="0.012 0.15 0.006" rgba="0.8 0.8 0.8 1"/>
      <site name="V0" pos="-0.05 -0.05 0.013" size="0.007"/>
      <site name="V1" pos="0.07 0.04 0.013" size="0.007"/>
      <site name="V2" pos="-0.05 0.2 0.013" size="0.007"/>
      <site name="V3" pos="0.3 -0.05 0.013" size="0.007"/>
      <body name="wb3" pos="0.15 -0.05 0.0115">
        <geom name="wb3_housing" type="box" size="0.0135 0.0115 0.0055" mass="0.010" rgba="0.1 0.4 0.8 1"/>
        <site name="wb3" type="box" size="0.0135 0.0115 0.0055"/>
      </body>
      <body name="ic3" pos="-0.05 0.1 0.0134">
        <geom name="ic3_housing" type="box" size="0.0131 0.0196 0.0074" mass="0.017" rgba="0.8 0.3 0.1 1"/>
        <site name="ic3" type="box" size="0.0131 0.0196 0.0074"/>
      </body>
    </body>
  </worldbody>
  <sensor>
    <gyro name="wb3_gyro" site="wb3"/>
    <accelerometer name="wb3_acc" site="wb3"/>
    <magnetometer name="wb3_mag" site="wb3"/>
    <framequat name="wb3_quat" objtype="site" objname="wb3"/>
    <gyro name="ic3_gyro" site="ic3"/>
    <accelerometer name="ic3_acc" site="ic3"/>
    <magnetometer name="ic3_mag" site="ic3"/>
    <framequat name="ic3_quat" objtype="site" objname="ic3"/>
  </sensor>
</mujoco>
