<!--
  pa10_6c.xml - MuJoCo 2.2 (MJCF) model of the Mitsubishi PA10-6C arm for the
  modicas simulator, with a wrist force/torque sensor and a default tool.

  Sources: /work/shared/reference/pa10-6c.md (data sheet) and the dissertation,
  chapter 6.1, equations (6.1)-(6.10) (Featherstone convention, l4 = l5 = 0).
  Verified against the firmware kinematics and the data sheet's reference poses by
  tests/unit/test_mujoco_oracle.cpp.

  Units: SI throughout (m, kg, s, N, rad). <compiler angle="radian">: every angle
  in this file (joint ranges) is in radians; the degrees are given in comments.
  No Euler angles are used anywhere: all frames are parallel to their parents at
  q = 0, so no body or site needs an orientation attribute.

  Kinematics (high confidence, data sheet):
    l1 = 0.317 m  base to shoulder (S2) along Z0
    l2 = 0.450 m  upper arm, S2 to E1
    l3 = 0.480 m  forearm, E1 to wrist centre
    l6 = 0.070 m  wrist centre to flange
    S1: hinge about +Z of the base, through the origin.
    S2, E1, W2: hinges about -X of the preceding frame (axis="-1 0 0"), so that
        R(-X, q) = [[1,0,0],[0,c,s],[0,-s,c]] as in (6.1) and (6.3) and, at
        S1 = 0, S2 > 0 leans the arm toward +Y.
    W1, W3: hinges about +Z of the preceding frame.
    The W1, W2 and W3 axes intersect at the wrist centre, the origin of the
    bodies W1_link, W2_link and W3_link. (The physical W1 bearing sits near
    the elbow; a hinge depends only on its axis line, so placing its anchor at
    the wrist centre changes neither kinematics nor dynamics.)
    All joints zero: arm straight up, flange at (0, 0, 1.317) with R_EE = I.
    Site "flange" = frame {EE} of (6.10): origin l6 along W3's z from the
    wrist centre, axes parallel to W3_link (z along the W3 axis).

  Masses (medium confidence, data sheet; measured on the 7C): base 3.04,
  S1 link 9.78, upper arm 11.9, forearm 4.3, wrist links W1 3.45, W2 1.46,
  W3 0.24 kg.

  Inertias: NO PUBLISHED INERTIA TENSORS EXIST for the PA10-6C links. Every
  body's inertia below is DERIVED FROM GEOMETRY: a solid homogeneous cylinder
  of the body's data-sheet mass, with a radius and length chosen from the
  arm's outline (stated per body), centred at the body's centre of mass:
    cylinder along its own axis a, mass m, radius r, length L:
      I_aa = m r^2 / 2,   I_perp = m (3 r^2 + L^2) / 12.
  Treat them as plausible defaults (good to perhaps a factor 2), not data.
  <compiler inertiafromgeom="false">: only the explicit <inertial> elements
  count; the geoms are visual only (contype = conaffinity = 0, so there are
  no self-collisions and no contacts at all in this model).

  Rotor inertia reflected to the link (data sheet, low confidence, wrist
  uncertain by a factor 10) is the joint armature: 0.75, 0.75, 0.2125, 0.00575,
  0.00575, 0.00575 kg m^2 for S1, S2, E1, W1, W2, W3.
  Joint damping (viscous friction, [N m s/rad]) is a modest guess: 2.0, 2.0,
  1.0, 0.2, 0.2, 0.2. Actuators, brakes, navigation and rendering: see
  "Plant additions" below.

  Simulation options:
    timestep 0.00065 s: the PA10 servo's inner loop rate, 1538 Hz
    (1/1538 = 0.000650195 s, rounded to the 0.65 ms the servo is quoted at).
    integrator Euler (MuJoCo's semi-implicit Euler), not RK4, because
      - MuJoCo's Euler integrates joint damping implicitly, so the damping
        (and the stiff velocity servo a later task adds) stays stable at this
        fixed step, while RK4 treats damping explicitly;
      - it costs one mj_forward per step (RK4 costs four), so the simulator
        keeps up with a 1538 Hz servo loop in real time under sanitizers;
      - one step = one servo cycle with a zero-order hold on the command,
        which is what the firmware sees on the real drive; contacts (a later
        patient model) are best supported by the Euler integrator.
    gravity (0, 0, -9.81) m/s^2 (base Z up).

  Force/torque sensor and tool (default tool only; the firmware's tool
  transform is configurable):
    body "ft_sensor": welded to the flange (no joint), origin at the flange,
      frame parallel to the flange frame. A 0.03 m thick sensor disk. It is
      MASSLESS in this model (the sensor's own tool-side mass is tared on the
      real system / belongs to the tool estimate), so the sensor reads exactly
      the load of the bodies beyond it.
    site "ft_site": the sensor's measuring frame, on the tool-side face of the
      sensor, 0.03 m along flange z, axes parallel to the flange frame.
    sensors "ft_force" / "ft_torque": MuJoCo's <force>/<torque> on ft_site,
      i.e. the interaction force/torque that the PARENT side (flange, sensor
      body) exerts on the subtree of the site's body (the sensor's tool side
      and the handle), expressed in the ft_site frame, torque about the
      ft_site origin. Sign: at rest the reading holds the tool up, F = -m_tool
      * gravity; at q = 0 (flange z up) ft_force = (0, 0, +m_tool * 9.81) N.
    body "handle": the default tool, 0.15 kg (a cylinder handle of radius
      0.015 m and length 0.06 m; the tool tip is massless), fixed beyond the
      sensor (no joint), origin at the ft_site plane.
    site "tcp": the tool tip, 0.10 m along flange z from the flange (0.03 m
      sensor + 0.07 m handle and tip), axes parallel to the flange frame.

  Plant additions (sim_hal/mujoco_plant.c, docs/plant.md):
    actuators: one <motor> per joint, gear 1, ctrlrange = the data sheet's
      torque limits (S1, S2 200 N m; E1 80; W1, W2 15; W3 10). The plant's
      PI velocity servo (in C, every MuJoCo step) writes their ctrl.
    brakes: one joint equality per joint ("S1_brake" .. "W3_brake"), inactive
      in the file. The plant activates one to apply that brake and sets its
      polycoef[0] to the angle at which it engaged (a single-joint equality
      locks the joint to qpos0 + polycoef[0], and qpos0 = 0 here). The brake
      is a rigid lock, no slip torque: the PA10's brakes are holding brakes.
      solref 0.002 (>= 2 timesteps), solimp 0.999/0.9999: the lock yields
      2e-7 rad under the arm's full gravity load instead of the 1e-3 rad of
      MuJoCo's default softness.
    navigation: mocap body "patient" (a visual box; moved by writing
      mocap_pos) with the marker site "patient_marker" on its top, the
      planning (image) frame "patient_image" at a corner of its top face,
      the fiducial sites "fiducial_1".."fiducial_4" on its top face; mocap
      body "pointer" (origin = site "pointer_tip", marker "pointer_marker"
      0.17 m up its axis); the tool
      marker site "tool_marker" on the handle; the camera site "nav_camera"
      (computer-vision convention: z along the line of sight, x to the
      right, y down in the image) at (1.6, -1.0, 1.5) m, looking at
      (0.6, 0, 0.4) m.
    rendering: camera "view34" (a 3/4 view of arm and patient), a skybox,
      a checker floor (the "floor" plane; visual only like every geom here)
      and two lights. The offscreen buffer is 1280 x 960.
-->
<mujoco model="pa10_6c">
  <compiler angle="radian" inertiafromgeom="false"/>

  <option timestep="0.00065" integrator="Euler" gravity="0 0 -9.81"/>

  <default>
    <geom contype="0" conaffinity="0" group="1" rgba="0.85 0.85 0.88 1"/>
    <joint type="hinge" limited="true"/>
  </default>

  <visual>
    <global offwidth="1280" offheight="960"/>
    <quality shadowsize="4096"/>
    <headlight ambient="0.25 0.25 0.25" diffuse="0.4 0.4 0.4" specular="0.1 0.1 0.1"/>
  </visual>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.65 0.8"
             rgb2="0.1 0.1 0.15" width="256" height="256"/>
    <texture name="checker" type="2d" builtin="checker" rgb1="0.32 0.33 0.38"
             rgb2="0.24 0.25 0.29" width="256" height="256"/>
    <material name="floor_mat" texture="checker" texrepeat="6 6" reflectance="0.1"/>
  </asset>

  <worldbody>
    <light name="top" pos="0 0 3" dir="0 0 -1" directional="true" castshadow="false"/>
    <light name="key" pos="1.5 -1.5 2.5" dir="-0.5 0.5 -0.8" diffuse="0.5 0.5 0.5"
           castshadow="true"/>
    <geom name="floor" type="plane" size="1.5 1.5 0.01" material="floor_mat"/>

    <!-- render camera: 3/4 view of the arm and the patient (MuJoCo camera
         convention: looks along its -z, y up). -->
    <camera name="view34" pos="1.75 -1.3 1.3" fovy="45"
            xyaxes="0.682318 0.731055 -0.000000  -0.265564 0.247860 0.931687"/>

    <!-- navigation camera (tracker) frame: z along the line of sight. -->
    <site name="nav_camera" pos="1.6 -1.0 1.5" size="0.03" group="3" rgba="0.9 0.9 0.2 1"
          xyaxes="0.707106781 0.707106781 0  0.434135371 -0.434135371 -0.789337038"/>

    <!-- patient: a mocap body (no dofs, not part of the arm's dynamics),
         top face at z = 0.30 m. -->
    <body name="patient" mocap="true" pos="0.65 0 0.2">
      <geom name="patient_v" type="box" size="0.15 0.25 0.1" rgba="0.85 0.65 0.55 1"/>
      <site name="patient_marker" pos="0.05 -0.15 0.1" size="0.012" rgba="1 0.5 0 1"/>
      <!-- the planning (image) frame of the box: its top face's corner at
           (-0.15, -0.25, +0.1), x y along the box's edges, z the surface
           normal (up), as a CT volume's first voxel would be placed. -->
      <site name="patient_image" pos="-0.15 -0.25 0.1" size="0.006" group="3"
            rgba="0.2 0.8 0.2 1"/>
      <!-- four fiducials on the top face (skin markers), not coplanar with
           the patient marker's centre, not collinear among themselves -->
      <site name="fiducial_1" pos="0.10 0.18 0.1" size="0.005" rgba="0.1 0.9 0.9 1"/>
      <site name="fiducial_2" pos="-0.11 0.15 0.1" size="0.005" rgba="0.1 0.9 0.9 1"/>
      <site name="fiducial_3" pos="-0.09 -0.12 0.1" size="0.005" rgba="0.1 0.9 0.9 1"/>
      <site name="fiducial_4" pos="0.12 -0.04 0.1" size="0.005" rgba="0.1 0.9 0.9 1"/>
    </body>

    <!-- pointer: a hand-held navigated probe, a mocap body whose origin is
         its tip (site "pointer_tip"); the shaft runs 0.15 m along +z, the
         marker array ("pointer_marker") at its end. Parked beside the box
         until SET pointer places it. -->
    <body name="pointer" mocap="true" pos="0.65 -0.4 0.35">
      <geom name="pointer_v" type="capsule" fromto="0 0 0  0 0 0.15" size="0.004"
            rgba="0.7 0.7 0.75 1"/>
      <site name="pointer_tip" pos="0 0 0" size="0.003" rgba="1 0 0 1"/>
      <site name="pointer_marker" pos="0 0 0.17" size="0.01" rgba="1 0.5 0 1"/>
    </body>

    <!-- base: fixed to the world (no joint), frame {0} at the origin.
         Inertia: cylinder along z, r = 0.10, L = 0.10, centre z = 0.05. -->
    <body name="base" pos="0 0 0">
      <inertial pos="0 0 0.05" mass="3.04"
                diaginertia="0.0101333333333333 0.0101333333333333 0.0152"/>
      <geom name="base_v" type="cylinder" fromto="0 0 0  0 0 0.10" size="0.10"/>

      <!-- S1 link (9.78 kg), turns about Z0.
           Inertia: cylinder along z, r = 0.09, L = 0.217 (z = 0.10 .. 0.317),
           centre z = 0.2085. -->
      <body name="S1_link" pos="0 0 0">
        <joint name="S1" axis="0 0 1" pos="0 0 0"
               range="-3.0892327760299634 3.0892327760299634"
               armature="0.75" damping="2.0"/>  <!-- +-177 deg -->
        <inertial pos="0 0 0.2085" mass="9.78"
                  diaginertia="0.058182035 0.058182035 0.039609"/>
        <geom name="S1_v" type="cylinder" fromto="0 0 0.10  0 0 0.317" size="0.09"/>
        <geom name="S2_housing_v" type="cylinder" fromto="-0.09 0 0.317  0.09 0 0.317"
              size="0.08" rgba="0.2 0.3 0.7 1"/>

        <!-- upper arm (11.9 kg), S2 at l1 = 0.317 on the S1 axis, turns about -X.
             Inertia: cylinder along z, r = 0.075, L = 0.45 (S2 .. E1),
             centre z = 0.225. -->
        <body name="upper_arm" pos="0 0 0.317">
          <joint name="S2" axis="-1 0 0" pos="0 0 0"
                 range="-1.5882496193148399 1.5882496193148399"
                 armature="0.75" damping="2.0"/>  <!-- +-91 deg -->
          <inertial pos="0 0 0.225" mass="11.9"
                    diaginertia="0.217546875 0.217546875 0.03346875"/>
          <geom name="upper_arm_v" type="capsule" fromto="0 0 0  0 0 0.45" size="0.075"/>

          <!-- forearm / E1 link (4.3 kg), E1 at l2 = 0.45 along the upper arm's
               z, turns about -X. Inertia: cylinder along z, r = 0.06, L = 0.20
               (elbow housing, E1 .. W1 bearing), centre z = 0.10. -->
          <body name="forearm" pos="0 0 0.45">
            <joint name="E1" axis="-1 0 0" pos="0 0 0"
                   range="-2.3911010752322315 2.3911010752322315"
                   armature="0.2125" damping="1.0"/>  <!-- +-137 deg -->
            <inertial pos="0 0 0.10" mass="4.3"
                      diaginertia="0.0182033333333333 0.0182033333333333 0.00774"/>
            <geom name="E1_housing_v" type="cylinder" fromto="-0.07 0 0  0.07 0 0"
                  size="0.07" rgba="0.2 0.3 0.7 1"/>
            <geom name="forearm_v" type="capsule" fromto="0 0 0  0 0 0.20" size="0.06"/>

            <!-- W1 link (3.45 kg), origin at the wrist centre, l3 = 0.48 along
                 the forearm's z; turns about +Z (the forearm axis).
                 Inertia: cylinder along z, r = 0.05, L = 0.28 (forearm
                 z = 0.20 .. 0.48, i.e. -0.28 .. 0 here), centre z = -0.14. -->
            <body name="W1_link" pos="0 0 0.48">
              <joint name="W1" axis="0 0 1" pos="0 0 0"
                     range="-4.4505895925855405 4.4505895925855405"
                     armature="0.00575" damping="0.2"/>  <!-- +-255 deg -->
              <inertial pos="0 0 -0.14" mass="3.45"
                        diaginertia="0.02469625 0.02469625 0.0043125"/>
              <geom name="W1_v" type="capsule" fromto="0 0 -0.28  0 0 -0.02" size="0.05"/>

              <!-- W2 link (1.46 kg), origin at the wrist centre, turns about -X.
                   Inertia: cylinder along x (the W2 axis), r = 0.045,
                   L = 0.10, centred at the wrist centre:
                   Ixx = m r^2/2, Iyy = Izz = m (3 r^2 + L^2)/12. -->
              <body name="W2_link" pos="0 0 0">
                <joint name="W2" axis="-1 0 0" pos="0 0 0"
                       range="-2.8797932657906435 2.8797932657906435"
                       armature="0.00575" damping="0.2"/>  <!-- +-165 deg -->
                <inertial pos="0 0 0" mass="1.46"
                          diaginertia="0.00147825 0.00195579166666667 0.00195579166666667"/>
                <geom name="W2_v" type="cylinder" fromto="-0.05 0 0  0.05 0 0"
                      size="0.045" rgba="0.2 0.3 0.7 1"/>

                <!-- W3 link (0.24 kg), origin at the wrist centre, turns about +Z;
                     carries the flange at l6 = 0.07 along its z.
                     Inertia: cylinder along z, r = 0.04, L = 0.03
                     (z = 0.04 .. 0.07, the flange disk), centre z = 0.055. -->
                <body name="W3_link" pos="0 0 0">
                  <joint name="W3" axis="0 0 1" pos="0 0 0"
                         range="-4.4505895925855405 4.4505895925855405"
                         armature="0.00575" damping="0.2"/>  <!-- +-255 deg -->
                  <inertial pos="0 0 0.055" mass="0.24"
                            diaginertia="0.000114 0.000114 0.000192"/>
                  <geom name="W3_v" type="cylinder" fromto="0 0 0.02  0 0 0.07" size="0.04"/>

                  <!-- frame {EE} of (6.10): the mechanical flange. -->
                  <site name="flange" pos="0 0 0.07" size="0.01" rgba="1 0 0 1"/>

                  <!-- wrist force/torque sensor, welded to the flange (massless,
                       see the header). -->
                  <body name="ft_sensor" pos="0 0 0.07">
                    <geom name="ft_sensor_v" type="cylinder" fromto="0 0 0  0 0 0.03"
                          size="0.035" rgba="0.6 0.6 0.6 1"/>
                    <site name="ft_site" pos="0 0 0.03" size="0.008" rgba="0 1 0 1"/>

                    <!-- default tool: handle 0.15 kg, tip massless; TCP 0.10 m along
                         flange z. Inertia: cylinder along z, r = 0.015,
                         L = 0.06, centre z = 0.03 (0.06 m from the flange). -->
                    <body name="handle" pos="0 0 0.03">
                      <inertial pos="0 0 0.03" mass="0.15"
                                diaginertia="5.34375e-05 5.34375e-05 1.6875e-05"/>
                      <geom name="handle_v" type="cylinder" fromto="0 0 0  0 0 0.06"
                            size="0.015" rgba="0.1 0.1 0.1 1"/>
                      <geom name="tip_v" type="capsule" fromto="0 0 0.06  0 0 0.07"
                            size="0.003" rgba="0.9 0.7 0.1 1"/>
                      <site name="tcp" pos="0 0 0.07" size="0.005" rgba="0 0 1 1"/>
                      <!-- the navigation marker array on the handle's side -->
                      <site name="tool_marker" pos="0.03 0 0.03" size="0.008" rgba="1 0.5 0 1"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="S1_motor" joint="S1" gear="1" ctrllimited="true" ctrlrange="-200 200"/>
    <motor name="S2_motor" joint="S2" gear="1" ctrllimited="true" ctrlrange="-200 200"/>
    <motor name="E1_motor" joint="E1" gear="1" ctrllimited="true" ctrlrange="-80 80"/>
    <motor name="W1_motor" joint="W1" gear="1" ctrllimited="true" ctrlrange="-15 15"/>
    <motor name="W2_motor" joint="W2" gear="1" ctrllimited="true" ctrlrange="-15 15"/>
    <motor name="W3_motor" joint="W3" gear="1" ctrllimited="true" ctrlrange="-10 10"/>
  </actuator>

  <equality>
    <joint name="S1_brake" joint1="S1" polycoef="0 0 0 0 0" active="false"
           solref="0.002 1" solimp="0.999 0.9999 0.001"/>
    <joint name="S2_brake" joint1="S2" polycoef="0 0 0 0 0" active="false"
           solref="0.002 1" solimp="0.999 0.9999 0.001"/>
    <joint name="E1_brake" joint1="E1" polycoef="0 0 0 0 0" active="false"
           solref="0.002 1" solimp="0.999 0.9999 0.001"/>
    <joint name="W1_brake" joint1="W1" polycoef="0 0 0 0 0" active="false"
           solref="0.002 1" solimp="0.999 0.9999 0.001"/>
    <joint name="W2_brake" joint1="W2" polycoef="0 0 0 0 0" active="false"
           solref="0.002 1" solimp="0.999 0.9999 0.001"/>
    <joint name="W3_brake" joint1="W3" polycoef="0 0 0 0 0" active="false"
           solref="0.002 1" solimp="0.999 0.9999 0.001"/>
  </equality>

  <sensor>
    <force name="ft_force" site="ft_site"/>
    <torque name="ft_torque" site="ft_site"/>
  </sensor>
</mujoco>
