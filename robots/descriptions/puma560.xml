<!--
  Unimation PUMA 560 on its pedestal (fixed base), with a wrist flange carrying a JR3 6-axis
  force/torque sensor.  Read by both pinocchio.buildModelFromMJCF and mujoco.MjModel.from_xml_path.

  SOURCES
  [AKB86] B. Armstrong, O. Khatib, J. Burdick, "The explicit dynamic model and inertial parameters
          of the PUMA 560 arm", Proc. IEEE ICRA 1986, pp. 510-518.
  [CA94]  P. Corke, B. Armstrong-Helouvry, "A search for consensus among model parameters reported
          for the PUMA 560 robot", Proc. IEEE ICRA 1994, pp. 1608-1613.
  The numbers are those of Peter Corke's Robotics Toolbox model `mdl_puma560` (MATLAB) /
  `models.DH.Puma560` (Python), which implements [AKB86] as reconciled by [CA94] ("params of 8/95"):
  standard DH, a2 = 0.4318, d3 = 0.15005, a3 = 0.0203, d4 = 0.4318 m,
  alpha = [pi/2, 0, -pi/2, pi/2, -pi/2, 0]; masses [0, 17.4, 4.8, 0.82, 0.34, 0.09] kg;
  CoM r_i and principal inertias [Ixx Iyy Izz] about the CoM, both in DH frame i;
  motor inertia Jm = [200e-6 x3, 33e-6 x3] kg m^2; gear ratios
  G = [-62.6111, 107.815, -53.7063, 76.0364, 71.923, 76.686]; motor-side viscous friction
  B = [1.48e-3, 0.817e-3, 1.38e-3, 71.2e-6, 82.6e-6, 36.7e-6] N m s/rad; motor-side Coulomb friction
  Tc (+/-) = [.395/-.435, .126/-.071, .132/-.105, 11.2e-3/-16.9e-3, 9.26e-3/-14.5e-3, 3.96e-3/-10.5e-3]
  N m; joint limits qlim (deg) = [+-160, -45..225, -225..45, -110..170, +-100, +-266]
  (Corke takes the limits from Wang & Chen, IEEE T-RA 7(4), 1991).

  CONVENTIONS
  * The world origin is on the floor under the robot.  The root body `pedestal` (no joint) is the
    PUMA trunk/column; the DH base frame {0} (the shoulder) is 0.6718 m above the floor (Corke's
    Python model uses d1 = 0.672 "from mounting surface to shoulder axis").
  * Body `linkI` carries hinge `jointI` about its local z axis at its origin; its frame is DH frame
    {I-1} rotated by theta_I about z_{I-1}.  The next body sits at pos = (a_I, 0, d_I),
    quat = Rx(alpha_I), so joint angles ARE the DH thetas, with zero = Corke's qz (upper arm
    horizontal along +x0, forearm vertical up, the "L" pose).  The DH frame {I} itself is the site
    `dh_frameI` in body `linkI`; DH frame {6} coincides with the frame of body `link6` and its origin
    is the wrist centre (site `wrist_center`).
  * Corke's nominal pose qn = (0, pi/4, pi, 0, pi/4, 0) has q3 = pi, outside Corke's own joint-3
    limit (-225..45 deg); in simulation use the equivalent q3 = -pi.
  * Inertials are Corke's values mapped from DH frame {I} into the body frame:
    pos = (a_I, 0, d_I) + Rx(alpha_I) r_I, and for alpha = +-pi/2 the Iyy/Izz entries swap.
  * Two deviations from Corke's set, both needed because MuJoCo rejects inertias that no rigid body
    can have (triangle inequality A + B >= C):
      - link 1: Corke gives m = 0, I = [0, 0.35, 0] in DH frame 1, i.e. only Izz = 0.35 about the
        joint-1 (vertical) axis.  Link 1 only ever rotates about that vertical axis (also on the
        mobile base, whose yaw axis is vertical too), so Ixx, Iyy of link 1 never enter the
        dynamics; they are set to 0.175 each.  MuJoCo also refuses a moving body of zero mass, so
        m1 = 1e-6 kg, placed at the shoulder point (on the joint-1 and joint-2 axes): it adds no
        gravity torque and no fixed-base inertia at all.
      - link 3: Corke's I3 = [0.066, 0.086, 0.0125] violates Ixx + Izz >= Iyy.  Izz3 (about the
        forearm axis z3) is raised from 0.0125 to 0.0200, the smallest value that is physical.  This
        changes only the joint-1 inertia, by at most 0.0075 kg m^2, and no gravity torque.
  * Joint armature = G^2 Jm (motor rotor inertia reflected through the gear):
      0.7840300, 2.324815, 0.5768733, 0.1907906, 0.1707063, 0.1940645 kg m^2.
  * Joint damping = B G^2 (viscous friction referred to the joint):
      5.801822, 9.496869, 3.980426, 0.4116452, 0.4272830, 0.2158233 N m s/rad.
  * Joint frictionloss = |G| (|Tc+| + |Tc-|)/2 (Coulomb friction referred to the joint):
      25.98361, 10.61978, 6.364197, 1.068311, 0.8544452, 0.5544398 N m.
    MuJoCo's frictionloss is symmetric, so the measured asymmetry (e.g. joint 1: +24.73 / -27.24 N m)
    is averaged.  Pinocchio 3.8's MJCF parser does not read frictionloss (model.friction stays 0).
    Damping and frictionloss are deliberately left uncompensated by the controllers: the real arm in
    the thesis had them.
  * Torque limits (actuatorfrcrange and motor ctrlrange), N m, joint side:
      [97.6, 186.4, 89.4, 24.2, 20.1, 21.3], the PUMA 560 maximum joint torques tabulated in [AKB86]
    (as they are commonly quoted; not re-checked against the paper for this file).
  * Velocity limits (joint `user`, rad/s, joint side): [1.917, 1.512, 2.402, 5.340, 5.089, 5.738].
    Derived, not a manufacturer figure: the motor-side voltage-saturation speeds
    [120, 163, 129, 406, 366, 440] rad/s measured in P. Corke, "Visual Control of Robots", 1996
    (Tables 2.18 / 2.21) divided by |G|.  Quoted from a secondary reading of that book; treat them
    as estimates.
  * Wrist flange: body `flange` (no joint, welded to link6) at the PUMA's mechanical tool flange,
    0.05625 m beyond the wrist centre along z6 (d6 of Lee / Corke 1996 Table 2.1; Corke's toolbox
    model itself uses a zero tool offset).  Its axes are those of DH frame 6 (z = tool axis).  It
    holds the JR3 sensor, modelled as a disc of radius 0.0335 m, thickness 0.025 m, 0.1 kg
    (dimensions/mass are estimates), occupying 0 <= z <= 0.025 of the flange frame.  Tools mount on
    the JR3 tool face, z = 0.025 m in the flange frame.  Sites: `flange` (= the body frame) and
    `ft_sensor` (JR3 measurement frame, assumed at the sensor's geometric centre z = 0.0125 m, axes
    of the flange).
  * F/T sensor sign convention (checked in MuJoCo 4.0.1 by pressing the probe tip down on a table
    with 10 N, wrist pointing down).  `ft_force` / `ft_torque` are the force and the torque (about
    the `ft_sensor` origin) that the parent `link6` exerts ON the body `flange` together with
    everything mounted below it (the JR3 disc and the tool), expressed in the `ft_sensor` site
    frame.  In free air, at rest, it reads the weight of the JR3 + tool pointing up (world +z,
    0.3 kg * 9.81 = 2.943 N with the probe).  Pressing the table with 10 N (site z = world -z) it
    read f = (0.006, 0.000, +7.051) N in the site frame, i.e. -(contact force on the tool) -
    (weight of flange + tool): 10 N - 2.943 N.  So the contact wrench on the tool is
        F_contact = -ft_force - m_tool_side * g_vec   (g_vec = (0, 0, -9.81) world, in the same frame),
    and the force the tool applies to the environment is ft_force + m_tool_side * g_vec (statics;
    while moving, the tool side's inertial forces enter as well).
  * Geoms (primitives only).  Pinocchio's MJCF parser classifies a geom as VISUAL if
    contype = conaffinity = 0, as COLLISION if group > 2, otherwise as both.  So visual geoms here
    are group 1, contype = conaffinity = 0 (never collide in MuJoCo); collision geoms are group 3
    (hidden in MuJoCo's viewer by default), contype = conaffinity = 1.  The upper arm (z2 ~ 0.19..0.30)
    and the forearm (z2 ~ 0.115..0.185) lie in disjoint slabs along the shoulder/elbow axis, so they
    cannot collide for any q2, q3.  Adjacent bodies are excluded in <contact>.
  * Every body has an explicit <inertial> (otherwise both parsers would derive mass from geoms).
  * Pinocchio 3.8 drops sites of the root body, and places sites of a jointless body nested two
    levels below a moving body wrongly; therefore no site is put on `pedestal`, and tool files put
    their sites directly under `flange` (see puma560_probe.xml).
  No floor, lights, cameras or <option> here: the simulator adds the scene.
-->
<mujoco model="puma560">
  <compiler angle="radian" autolimits="true"/>
  <size nuser_jnt="1"/>

  <worldbody>
    <body name="pedestal" pos="0 0 0">
      <!-- PUMA trunk/column: mass is an estimate (only matters on the mobile base) -->
      <inertial pos="0 0 0.3" mass="30" diaginertia="1.0 1.0 0.15"/>
      <geom name="pedestal_foot_vis" type="cylinder" pos="0 0 0.01" size="0.16 0.01"
            contype="0" conaffinity="0" group="1" rgba="0.35 0.35 0.38 1"/>
      <geom name="pedestal_column_vis" type="cylinder" pos="0 0 0.27" size="0.085 0.25"
            contype="0" conaffinity="0" group="1" rgba="0.35 0.35 0.38 1"/>
      <geom name="pedestal_column_col" type="cylinder" pos="0 0 0.275" size="0.085 0.255"
            group="3"/>

      <body name="link1" pos="0 0 0.6718">
        <joint name="joint1" type="hinge" axis="0 0 1" pos="0 0 0"
               range="-2.792526803190927 2.792526803190927" actuatorfrcrange="-97.6 97.6"
               armature="0.7840300" damping="5.801822" frictionloss="25.98361" user="1.917"/>
        <inertial pos="0 0 0" mass="1e-6" diaginertia="0.175 0.175 0.35"/>
        <site name="dh_frame1" pos="0 0 0" quat="1 1 0 0" size="0.01"/>
        <geom name="link1_housing_vis" type="cylinder" pos="0 0 -0.05" size="0.095 0.08"
              contype="0" conaffinity="0" group="1" rgba="0.9 0.88 0.8 1"/>
        <geom name="link1_boss_vis" type="cylinder" fromto="0 0 0 0 -0.10 0" size="0.07"
              contype="0" conaffinity="0" group="1" rgba="0.9 0.88 0.8 1"/>
        <geom name="link1_housing_col" type="cylinder" pos="0 0 -0.05" size="0.095 0.08" group="3"/>

        <body name="link2" pos="0 0 0" quat="1 1 0 0">
          <joint name="joint2" type="hinge" axis="0 0 1" pos="0 0 0"
                 range="-0.7853981633974483 3.9269908169872414" actuatorfrcrange="-186.4 186.4"
                 armature="2.324815" damping="9.496869" frictionloss="10.61978" user="1.512"/>
          <!-- r2 = (-0.3638, 0.006, 0.2275) in DH frame 2 = body frame shifted by a2 along x -->
          <inertial pos="0.068 0.006 0.2275" mass="17.4" diaginertia="0.13 0.524 0.539"/>
          <site name="dh_frame2" pos="0.4318 0 0" size="0.01"/>
          <geom name="link2_shoulder_vis" type="cylinder" fromto="0 0 0.19 0 0 0.30" size="0.075"
                contype="0" conaffinity="0" group="1" rgba="0.9 0.88 0.8 1"/>
          <geom name="link2_arm_vis" type="capsule" fromto="0 0 0.245 0.4318 0 0.245" size="0.055"
                contype="0" conaffinity="0" group="1" rgba="0.9 0.88 0.8 1"/>
          <geom name="link2_elbow_vis" type="cylinder" fromto="0.4318 0 0.19 0.4318 0 0.30"
                size="0.06" contype="0" conaffinity="0" group="1" rgba="0.9 0.88 0.8 1"/>
          <geom name="link2_arm_col" type="capsule" fromto="0 0 0.245 0.4318 0 0.245" size="0.055"
                group="3"/>

          <body name="link3" pos="0.4318 0 0">
            <joint name="joint3" type="hinge" axis="0 0 1" pos="0 0 0"
                   range="-3.9269908169872414 0.7853981633974483" actuatorfrcrange="-89.4 89.4"
                   armature="0.5768733" damping="3.980426" frictionloss="6.364197" user="2.402"/>
            <!-- r3 = (-0.0203, -0.0141, 0.070) in DH frame 3; Izz3 raised 0.0125 -> 0.0200 (see top) -->
            <inertial pos="0 0.070 0.16415" mass="4.8" diaginertia="0.066 0.0200 0.086"/>
            <site name="dh_frame3" pos="0.0203 0 0.15005" quat="1 -1 0 0" size="0.01"/>
            <geom name="link3_elbow_vis" type="cylinder" fromto="0.0203 0 0.115 0.0203 0 0.185"
                  size="0.05" contype="0" conaffinity="0" group="1" rgba="0.9 0.88 0.8 1"/>
            <geom name="link3_forearm_vis" type="capsule" fromto="0.0203 -0.04 0.15005 0.0203 0.33 0.15005"
                  size="0.035" contype="0" conaffinity="0" group="1" rgba="0.9 0.88 0.8 1"/>
            <geom name="link3_forearm_col" type="capsule"
                  fromto="0.0203 -0.04 0.15005 0.0203 0.33 0.15005" size="0.035" group="3"/>
            <!-- contact point of the multi-link experiment (Ch. 4.4.2): on the forearm's axis, 0.2 m
                 from joint 4's axis; z along the forearm (towards the wrist) -->
            <site name="link3_contact" pos="0.0203 0.2 0.15005" quat="1 -1 0 0" size="0.006"/>

            <body name="link4" pos="0.0203 0 0.15005" quat="1 -1 0 0">
              <joint name="joint4" type="hinge" axis="0 0 1" pos="0 0 0"
                     range="-1.9198621771937625 2.9670597283903604" actuatorfrcrange="-24.2 24.2"
                     armature="0.1907906" damping="0.4116452" frictionloss="1.068311" user="5.340"/>
              <!-- r4 = (0, 0.019, 0) in DH frame 4 -->
              <inertial pos="0 0 0.4508" mass="0.82" diaginertia="1.8e-3 1.8e-3 1.3e-3"/>
              <site name="dh_frame4" pos="0 0 0.4318" quat="1 1 0 0" size="0.01"/>
              <geom name="link4_wrist_vis" type="cylinder" fromto="0 0 0.335 0 0 0.395" size="0.038"
                    contype="0" conaffinity="0" group="1" rgba="0.3 0.3 0.32 1"/>
              <geom name="link4_wrist_col" type="cylinder" fromto="0 0 0.335 0 0 0.395" size="0.038"
                    group="3"/>

              <body name="link5" pos="0 0 0.4318" quat="1 1 0 0">
                <joint name="joint5" type="hinge" axis="0 0 1" pos="0 0 0"
                       range="-1.7453292519943295 1.7453292519943295" actuatorfrcrange="-20.1 20.1"
                       armature="0.1707063" damping="0.4272830" frictionloss="0.8544452" user="5.089"/>
                <inertial pos="0 0 0" mass="0.34" diaginertia="0.3e-3 0.3e-3 0.4e-3"/>
                <site name="dh_frame5" pos="0 0 0" quat="1 -1 0 0" size="0.01"/>
                <geom name="link5_vis" type="cylinder" pos="0 0 0" size="0.03 0.035"
                      contype="0" conaffinity="0" group="1" rgba="0.3 0.3 0.32 1"/>
                <geom name="link5_col" type="cylinder" pos="0 0 0" size="0.03 0.035" group="3"/>

                <body name="link6" pos="0 0 0" quat="1 -1 0 0">
                  <joint name="joint6" type="hinge" axis="0 0 1" pos="0 0 0"
                         range="-4.642575810304916 4.642575810304916" actuatorfrcrange="-21.3 21.3"
                         armature="0.1940645" damping="0.2158233" frictionloss="0.5544398"
                         user="5.738"/>
                  <inertial pos="0 0 0.032" mass="0.09" diaginertia="0.15e-3 0.15e-3 0.04e-3"/>
                  <site name="dh_frame6" pos="0 0 0" size="0.01"/>
                  <site name="wrist_center" pos="0 0 0" size="0.012"/>
                  <geom name="link6_vis" type="cylinder" fromto="0 0 0.035 0 0 0.05625" size="0.03"
                        contype="0" conaffinity="0" group="1" rgba="0.2 0.2 0.22 1"/>
                  <geom name="link6_col" type="cylinder" fromto="0 0 0.035 0 0 0.05625" size="0.03"
                        group="3"/>

                  <!-- PUMA tool flange + JR3 F/T sensor (no joint: welded to link6) -->
                  <body name="flange" pos="0 0 0.05625">
                    <!-- JR3 disc r = 0.0335, h = 0.025, 0.1 kg (estimate) -->
                    <inertial pos="0 0 0.0125" mass="0.1"
                              diaginertia="3.326458e-5 3.326458e-5 5.611250e-5"/>
                    <site name="flange" pos="0 0 0" size="0.008"/>
                    <site name="ft_sensor" pos="0 0 0.0125" size="0.008"/>
                    <geom name="jr3_vis" type="cylinder" pos="0 0 0.0125" size="0.0335 0.0125"
                          contype="0" conaffinity="0" group="1" rgba="0.7 0.7 0.75 1"/>
                    <geom name="jr3_col" type="cylinder" pos="0 0 0.0125" size="0.0335 0.0125"
                          group="3"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude body1="pedestal" body2="link1"/>
    <exclude body1="link1" body2="link2"/>
    <exclude body1="link2" body2="link3"/>
    <exclude body1="link3" body2="link4"/>
    <exclude body1="link4" body2="link5"/>
    <exclude body1="link5" body2="link6"/>
    <exclude body1="link6" body2="flange"/>
    <!-- wrist parts share one housing; joint limits, not geometry, keep them apart -->
    <exclude body1="link4" body2="link6"/>
    <exclude body1="link4" body2="flange"/>
    <exclude body1="link5" body2="flange"/>
  </contact>

  <actuator>
    <motor name="joint1" joint="joint1" gear="1" ctrlrange="-97.6 97.6"/>
    <motor name="joint2" joint="joint2" gear="1" ctrlrange="-186.4 186.4"/>
    <motor name="joint3" joint="joint3" gear="1" ctrlrange="-89.4 89.4"/>
    <motor name="joint4" joint="joint4" gear="1" ctrlrange="-24.2 24.2"/>
    <motor name="joint5" joint="joint5" gear="1" ctrlrange="-20.1 20.1"/>
    <motor name="joint6" joint="joint6" gear="1" ctrlrange="-21.3 21.3"/>
  </actuator>

  <sensor>
    <force name="ft_force" site="ft_sensor"/>
    <torque name="ft_torque" site="ft_sensor"/>
  </sensor>
</mujoco>
