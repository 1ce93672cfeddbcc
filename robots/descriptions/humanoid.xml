<?xml version="1.0" encoding="utf-8"?>
<!--
  humanoid.xml - human-like whole-body humanoid (31 actuated joints + free-floating pelvis)
  for the whole-body-control library (J. Park, "Control Strategies for Robots in Contact",
  Ch. 5: standing, walking, jumping, ladder climbing, window wiping).

  Read by BOTH pinocchio.buildModelFromMJCF / buildGeomFromMJCF (Pinocchio 3.8) and
  mujoco.MjModel.from_xml_path (MuJoCo 4.0).  The simulator adds floor, lights, options.

  ANTHROPOMETRY
  Segment masses, centre-of-mass positions and radii of gyration:
    P. de Leva (1996), "Adjustments to Zatsiorsky-Seluyanov's segment inertia parameters",
    J. Biomech. 29(9):1223-1230, Table 4, MALE columns
    (mass % of body mass; CoM % of segment length measured from the FIRST landmark;
     radii of gyration % of segment length about the sagittal, transverse, longitudinal axes).
  Body mass M = 70 kg applied to the fractions (the 17 robot joint connectors add 0.85 kg,
  total 70.85 kg).  Stature H = 1.75 m (top of the head sphere with soles at z = 0).
  Segment lengths = de Leva's male segment lengths x K, K = 0.984374: de Leva's lengths are
  landmark-to-landmark distances that are not collinear in standing (e.g. VERT-CERV is inclined),
  so stacking ankle-knee-hip-navel-xiphoid-C7-vertex plus the ankle height overshoots his 1.741 m
  stature; K makes the stacked robot exactly 1.75 m tall:
    H = h_ankle + K*(440.3 + 422.2 + 145.7 + 215.5 + 242.1 + 242.9) mm,
    h_ankle = 0.068 m (~0.039 H, Drillis & Contini 1966 foot height).
  Axes of the radii of gyration (model frame: x forward, y left, z up): "sagittal" = the axis in
  the sagittal plane normal to the segment's long axis (x for upright segments), "transverse" =
  medio-lateral axis (y), "longitudinal" = long axis (z for upright segments).  I = m (r L)^2,
  principal axes aligned with the body frame; all satisfy the triangle inequality.
  Trunk: de Leva's trunk is split as in his Table 4 into lower trunk (OMPH-MIDH) -> pelvis,
  middle trunk (XYPH-OMPH) -> abdomen (welded to torso), upper trunk (CERV-XYPH) -> torso (chest).
  Widths (not in de Leva): hip joint centres +-0.09 m, shoulder joint centres +-0.2 m,
  0.11 m below C7.
  Robot joint connectors (hip_yaw/roll links, ankle links, waist/neck/shoulder/wrist links) have no
  anatomical counterpart: 0.05 kg each, inertia of a 0.03 m solid sphere (1.8e-05 kg m^2).
  Every moving body has an explicit <inertial>; inertiafromgeom="false" so geoms never add mass.

  KINEMATICS / CONVENTIONS
  Neutral pose (all joints 0): standing straight, arms hanging at the sides with the palms facing
  the thighs (medially), soles flat.  Joint axes are +x (forward), +y (left) or +z (up) in the
  neutral pose: hip/knee/ankle/shoulder/elbow pitch about +y (knee flexion > 0, elbow flexion < 0,
  hip and shoulder flexion < 0, ankle plantarflexion > 0, waist/neck pitch forward > 0).
  Free joint "root" on the pelvis (the thesis's 6 virtual joints).  The pelvis body pos puts
  the soles at z = 0 in MuJoCo's qpos0 = (0 0 0.91702 1 0 0 0 0 ...).
  NOTE Pinocchio: buildModelFromMJCF turns the pelvis body pos into the free joint's placement,
  so Pinocchio's q[0:3] = MuJoCo qpos[0:3] - (0 0 0.91702) (pin.neutral(model) also stands on
  the ground); Pinocchio quaternion is (x y z w), MuJoCo's (w x y z); Pinocchio free-flyer linear
  velocity is in the pelvis frame, MuJoCo's in the world frame (angular: both pelvis frame).
  Sites (Pinocchio OP_FRAMEs): l_sole r_sole l_hand r_hand torso pelvis head.  The bodies pelvis,
  torso, head, l_hand, r_hand have their origin and orientation AT the site of the same name, so
  Pinocchio's BODY frame and OP_FRAME of that name coincide (joints are placed with joint pos).
  Pinocchio 3.8 raises "Several frames match" for model.getFrameId("torso") etc.: pass the type,
  e.g. model.getFrameId("l_hand", pinocchio.FrameType.OP_FRAME) (BODY gives the same placement).
  Velocity limits [rad/s] are the joint "user" value (MuJoCo jnt_user[:,0]; Pinocchio ignores it).
  Torque limits [N m]: joint actuatorfrcrange (Pinocchio effortLimit) = motor ctrlrange (gear 1).

  GEOMS
  pinocchio.buildGeomFromMJCF classifies a geom as VISUAL-only if contype="0" and conaffinity="0",
  as COLLISION-only if group > 2, otherwise as BOTH.  Here: class "visual" = contype 0,
  conaffinity 0, group 1 (MuJoCo never collides them); class "collision" = contype 1,
  conaffinity 1, group 3 (hidden by default in the MuJoCo viewer).  Pinocchio names geometry
  objects "<body>_<index>" (index per type), not by the MJCF geom name.  Primitives only.
-->
<mujoco model="humanoid">
  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>
  <size nuser_jnt="1"/>

  <default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1" density="0"/>
    </default>
    <default class="collision">
      <geom contype="1" conaffinity="1" group="3" density="0" rgba="0.9 0.2 0.2 0.35"/>
      <default class="grip">
        <!-- feet and hands: friction about 1 -->
        <geom friction="1.0 0.005 0.0001"/>
      </default>
    </default>
    <!-- actuated joints: rotor inertia reflected through the gear (armature) and viscous damping -->
    <default class="hip">      <joint armature="0.05" damping="1.0"/></default>
    <default class="knee">     <joint armature="0.08" damping="1.0"/></default>
    <default class="ankle">    <joint armature="0.04" damping="0.8"/></default>
    <default class="waist">    <joint armature="0.05" damping="1.0"/></default>
    <default class="neck">     <joint armature="0.01" damping="0.2"/></default>
    <default class="shoulder"> <joint armature="0.03" damping="0.5"/></default>
    <default class="elbow">    <joint armature="0.02" damping="0.3"/></default>
    <default class="wrist">    <joint armature="0.02" damping="0.1"/></default>
  </default>

  <worldbody>
    <!-- PELVIS = de Leva LOWER TRUNK (OMPH-MIDH): L = 145.7 mm x K = 0.14342 m; m = 0.1117 x 70 kg = 7.8190 kg;
         CoM 0.6115 L from OMPH = 0.05572 m above MIDH (body origin = mid-point of the hip joint centres);
         r_sag/trans/long = 0.615/0.551/0.587 L.  pos z = pelvis height 0.91702 m = h_ankle + shank + thigh. -->
    <body name="pelvis" pos="0 0 0.91702">
      <freejoint name="root"/>
      <inertial pos="0 0 0.0557187" mass="7.819" diaginertia="0.0608304 0.0488286 0.0554175"/>
      <site name="pelvis" pos="0 0 0" size="0.01"/>
      <geom name="pelvis_col" class="collision" type="capsule" fromto="0 -0.05 0.04 0 0.05 0.04" size="0.1"/>
      <geom name="pelvis_vis" class="visual" type="ellipsoid" pos="0 0 0.04" size="0.11 0.155 0.1" rgba="0.25 0.27 0.33 1"/>
      <body name="l_hip_yaw_link" pos="0 0.09 0">
        <!-- connector (no anatomical segment) -->
        <inertial pos="0 0 0" mass="0.05" diaginertia="1.8e-05 1.8e-05 1.8e-05"/>
        <joint name="l_hip_yaw" class="hip" axis="0 0 1" range="-0.7 0.7" actuatorfrcrange="-200 200" user="10"/>
        <geom name="l_hip_ball" class="visual" type="sphere" size="0.075" rgba="0.55 0.55 0.58 1"/>
        <body name="l_hip_roll_link">
          <!-- connector (no anatomical segment) -->
          <inertial pos="0 0 0" mass="0.05" diaginertia="1.8e-05 1.8e-05 1.8e-05"/>
          <joint name="l_hip_roll" class="hip" axis="1 0 0" range="-0.5 0.8" actuatorfrcrange="-250 250" user="10"/>
          <body name="l_thigh">
            <!-- THIGH (de Leva HJC-KJC): L = 422.2 mm x K = 0.4156 m; m = 0.1416 x 70 kg = 9.9120 kg;
                 CoM 0.4095 L = 0.17019 m below the hip joint centre (body origin);
                 r_sag/trans/long = 0.329/0.329/0.149 L -> Ixx/Iyy/Izz = m (r L)^2 -->
            <inertial pos="0 0 -0.170188" mass="9.912" diaginertia="0.185312 0.185312 0.0380089"/>
            <joint name="l_hip_pitch" class="hip" axis="0 1 0" range="-2.2 0.5" actuatorfrcrange="-250 250" user="10"/>
            <geom name="l_thigh_col" class="collision" type="capsule" fromto="0 0 -0.06 0 0 -0.36" size="0.065"/>
            <geom name="l_thigh_vis" class="visual" type="capsule" fromto="0 0 -0.05 0 0 -0.37" size="0.068" rgba="0.15 0.30 0.60 1"/>
            <body name="l_shin" pos="0 0 -0.4156">
              <!-- SHANK (de Leva KJC-AJC, alternative shank definition): L = 440.3 mm x K = 0.43342 m;
                   m = 0.0433 x 70 kg = 3.0310 kg; CoM 0.4395 L = 0.19049 m below the knee joint centre;
                   r_sag/trans/long = 0.251/0.246/0.102 L -->
              <inertial pos="0 0 -0.190488" mass="3.031" diaginertia="0.0358716 0.0344567 0.00592385"/>
              <joint name="l_knee" class="knee" axis="0 1 0" range="-0.05 2.4" actuatorfrcrange="-300 300" user="12"/>
              <geom name="l_knee_ball" class="visual" type="sphere" size="0.058" rgba="0.55 0.55 0.58 1"/>
              <geom name="l_shin_col" class="collision" type="capsule" fromto="0 0 -0.04 0 0 -0.37" size="0.05"/>
              <geom name="l_shin_vis" class="visual" type="capsule" fromto="0 0 -0.03 0 0 -0.38" size="0.052" rgba="0.25 0.45 0.75 1"/>
              <body name="l_ankle_link" pos="0 0 -0.43342">
                <!-- connector (no anatomical segment) -->
                <inertial pos="0 0 0" mass="0.05" diaginertia="1.8e-05 1.8e-05 1.8e-05"/>
                <joint name="l_ankle_pitch" class="ankle" axis="0 1 0" range="-0.7 0.8" actuatorfrcrange="-150 150" user="12"/>
                <body name="l_foot">
                  <!-- FOOT (de Leva HEEL-TTIP): L = sole length 0.25 m (258.1 mm x K = 0.2541 m, rounded to the sole);
                       m = 0.0137 x 70 kg = 0.9590 kg; CoM 0.4415 L = 0.11038 m ahead of the heel (heel at x = -0.090 m
                       from the ankle axis -> x = 0.02038); CoM height (not in de Leva) midway between sole and ankle axis;
                       long axis = x: Ixx = m (0.124 L)^2, Iyy = m (0.245 L)^2 (transverse), Izz = m (0.257 L)^2 (sagittal) -->
                  <inertial pos="0.020375 0 -0.034" mass="0.959" diaginertia="0.000921599 0.00359775 0.00395881"/>
                  <joint name="l_ankle_roll" class="ankle" axis="1 0 0" range="-0.5 0.35" actuatorfrcrange="-150 150" user="12"/>
                  <!-- SOLE: rectangle 0.25 m long (x) x 0.11 m wide (y).  The collision box below is centred on
                       the site horizontally and its bottom face contains the site; site z axis = sole normal (up), x forward -->
                  <site name="l_sole" pos="0.035 0 -0.068" size="0.01"/>
                  <geom name="l_foot_col" class="grip" type="box" pos="0.035 0 -0.043" size="0.125 0.055 0.025"/>
                  <geom name="l_foot_vis" class="visual" type="box" pos="0.035 0 -0.043" size="0.125 0.055 0.025" rgba="0.15 0.15 0.18 1"/>
                  <geom name="l_ankle_vis" class="visual" type="sphere" size="0.045" rgba="0.55 0.55 0.58 1"/>
                  <geom name="l_instep_vis" class="visual" type="capsule" fromto="-0.02 0 -0.02 0.12 0 -0.035" size="0.035" rgba="0.15 0.15 0.18 1"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="r_hip_yaw_link" pos="0 -0.09 0">
        <!-- connector (no anatomical segment) -->
        <inertial pos="0 0 0" mass="0.05" diaginertia="1.8e-05 1.8e-05 1.8e-05"/>
        <joint name="r_hip_yaw" class="hip" axis="0 0 1" range="-0.7 0.7" actuatorfrcrange="-200 200" user="10"/>
        <geom name="r_hip_ball" class="visual" type="sphere" size="0.075" rgba="0.55 0.55 0.58 1"/>
        <body name="r_hip_roll_link">
          <!-- connector (no anatomical segment) -->
          <inertial pos="0 0 0" mass="0.05" diaginertia="1.8e-05 1.8e-05 1.8e-05"/>
          <joint name="r_hip_roll" class="hip" axis="1 0 0" range="-0.8 0.5" actuatorfrcrange="-250 250" user="10"/>
          <body name="r_thigh">
            <!-- THIGH (de Leva HJC-KJC): L = 422.2 mm x K = 0.4156 m; m = 0.1416 x 70 kg = 9.9120 kg;
                 CoM 0.4095 L = 0.17019 m below the hip joint centre (body origin);
                 r_sag/trans/long = 0.329/0.329/0.149 L -> Ixx/Iyy/Izz = m (r L)^2 -->
            <inertial pos="0 0 -0.170188" mass="9.912" diaginertia="0.185312 0.185312 0.0380089"/>
            <joint name="r_hip_pitch" class="hip" axis="0 1 0" range="-2.2 0.5" actuatorfrcrange="-250 250" user="10"/>
            <geom name="r_thigh_col" class="collision" type="capsule" fromto="0 0 -0.06 0 0 -0.36" size="0.065"/>
            <geom name="r_thigh_vis" class="visual" type="capsule" fromto="0 0 -0.05 0 0 -0.37" size="0.068" rgba="0.15 0.30 0.60 1"/>
            <body name="r_shin" pos="0 0 -0.4156">
              <!-- SHANK (de Leva KJC-AJC, alternative shank definition): L = 440.3 mm x K = 0.43342 m;
                   m = 0.0433 x 70 kg = 3.0310 kg; CoM 0.4395 L = 0.19049 m below the knee joint centre;
                   r_sag/trans/long = 0.251/0.246/0.102 L -->
              <inertial pos="0 0 -0.190488" mass="3.031" diaginertia="0.0358716 0.0344567 0.00592385"/>
              <joint name="r_knee" class="knee" axis="0 1 0" range="-0.05 2.4" actuatorfrcrange="-300 300" user="12"/>
              <geom name="r_knee_ball" class="visual" type="sphere" size="0.058" rgba="0.55 0.55 0.58 1"/>
              <geom name="r_shin_col" class="collision" type="capsule" fromto="0 0 -0.04 0 0 -0.37" size="0.05"/>
              <geom name="r_shin_vis" class="visual" type="capsule" fromto="0 0 -0.03 0 0 -0.38" size="0.052" rgba="0.25 0.45 0.75 1"/>
              <body name="r_ankle_link" pos="0 0 -0.43342">
                <!-- connector (no anatomical segment) -->
                <inertial pos="0 0 0" mass="0.05" diaginertia="1.8e-05 1.8e-05 1.8e-05"/>
                <joint name="r_ankle_pitch" class="ankle" axis="0 1 0" range="-0.7 0.8" actuatorfrcrange="-150 150" user="12"/>
                <body name="r_foot">
                  <!-- FOOT (de Leva HEEL-TTIP): L = sole length 0.25 m (258.1 mm x K = 0.2541 m, rounded to the sole);
                       m = 0.0137 x 70 kg = 0.9590 kg; CoM 0.4415 L = 0.11038 m ahead of the heel (heel at x = -0.090 m
                       from the ankle axis -> x = 0.02038); CoM height (not in de Leva) midway between sole and ankle axis;
                       long axis = x: Ixx = m (0.124 L)^2, Iyy = m (0.245 L)^2 (transverse), Izz = m (0.257 L)^2 (sagittal) -->
                  <inertial pos="0.020375 0 -0.034" mass="0.959" diaginertia="0.000921599 0.00359775 0.00395881"/>
                  <joint name="r_ankle_roll" class="ankle" axis="1 0 0" range="-0.35 0.5" actuatorfrcrange="-150 150" user="12"/>
                  <!-- SOLE: rectangle 0.25 m long (x) x 0.11 m wide (y).  The collision box below is centred on
                       the site horizontally and its bottom face contains the site; site z axis = sole normal (up), x forward -->
                  <site name="r_sole" pos="0.035 0 -0.068" size="0.01"/>
                  <geom name="r_foot_col" class="grip" type="box" pos="0.035 0 -0.043" size="0.125 0.055 0.025"/>
                  <geom name="r_foot_vis" class="visual" type="box" pos="0.035 0 -0.043" size="0.125 0.055 0.025" rgba="0.15 0.15 0.18 1"/>
                  <geom name="r_ankle_vis" class="visual" type="sphere" size="0.045" rgba="0.55 0.55 0.58 1"/>
                  <geom name="r_instep_vis" class="visual" type="capsule" fromto="-0.02 0 -0.02 0.12 0 -0.035" size="0.035" rgba="0.15 0.15 0.18 1"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="waist_yaw_link" pos="0 0 0.14342">
        <!-- connector (no anatomical segment); origin = OMPH (navel level), the waist joint centre -->
        <inertial pos="0 0 0" mass="0.05" diaginertia="1.8e-05 1.8e-05 1.8e-05"/>
        <joint name="waist_yaw" class="waist" axis="0 0 1" range="-1 1" actuatorfrcrange="-150 150" user="8"/>
        <body name="waist_roll_link">
          <!-- connector (no anatomical segment) -->
          <inertial pos="0 0 0" mass="0.05" diaginertia="1.8e-05 1.8e-05 1.8e-05"/>
          <joint name="waist_roll" class="waist" axis="1 0 0" range="-0.5 0.5" actuatorfrcrange="-150 150" user="8"/>
          <!-- TORSO (chest) = de Leva UPPER TRUNK (CERV-XYPH, alternative definition): L = 242.1 mm x K = 0.23832 m;
               m = 0.1596 x 70 kg = 11.1720 kg; CoM 0.5066 L = 0.12073 m below C7.  Body origin = "torso" site =
               upper-trunk CoM (z = 1.39016 m in the neutral pose); waist_pitch joint placed at OMPH with joint pos.
               r_sag/trans/long = 0.505/0.320/0.465 L -->
          <body name="torso" pos="0 0 0.329717">
            <inertial pos="0 0 0" mass="11.172" diaginertia="0.161821 0.0649758 0.137201"/>
            <joint name="waist_pitch" class="waist" axis="0 1 0" pos="0 0 -0.329717" range="-0.4 1" actuatorfrcrange="-150 150" user="8"/>
            <site name="torso" pos="0 0 0" size="0.01"/>
            <geom name="chest_col" class="collision" type="capsule" fromto="0 -0.045 0 0 0.045 0" size="0.1"/>
            <geom name="chest_vis" class="visual" type="ellipsoid" pos="0 0 0.01" size="0.11 0.15 0.13" rgba="0.20 0.40 0.75 1"/>
            <geom name="shoulders_vis" class="visual" type="capsule" fromto="0 -0.17 0.0107329 0 0.17 0.0107329" size="0.05" rgba="0.20 0.40 0.75 1"/>
            <geom name="neck_base_vis" class="visual" type="capsule" fromto="0 0 0.05 0 0 0.120733" size="0.06" rgba="0.20 0.40 0.75 1"/>
            <!-- ABDOMEN = de Leva MIDDLE TRUNK (XYPH-OMPH): L = 215.5 mm x K = 0.21213 m; m = 0.1633 x 70 kg = 11.4310 kg;
                 CoM 0.4502 L = 0.09550 m below XYPH (body origin, welded to the torso: no joint;
                 Pinocchio merges it into the waist_pitch joint inertia and keeps a BODY frame "abdomen");
                 r_sag/trans/long = 0.482/0.383/0.468 L -->
            <body name="abdomen" pos="0 0 -0.117587">
              <inertial pos="0 0 -0.0955009" mass="11.431" diaginertia="0.119504 0.0754546 0.112663"/>
              <geom name="abdomen_col" class="collision" type="capsule" fromto="0 -0.045 -0.1 0 0.045 -0.1" size="0.095"/>
              <geom name="abdomen_vis" class="visual" type="ellipsoid" pos="0 0 -0.1" size="0.1 0.135 0.12" rgba="0.30 0.50 0.80 1"/>
            </body>
            <body name="neck_yaw_link" pos="0 0 0.120733">
              <!-- connector (no anatomical segment); origin = C7 (CERV), the neck joint centre -->
              <inertial pos="0 0 0" mass="0.05" diaginertia="1.8e-05 1.8e-05 1.8e-05"/>
              <joint name="neck_yaw" class="neck" axis="0 0 1" range="-1.2 1.2" actuatorfrcrange="-20 20" user="8"/>
              <!-- HEAD (+neck) = de Leva HEAD (VERT-CERV, alternative definition): L = 242.9 mm x K = 0.2391 m;
                   m = 0.0694 x 70 kg = 4.8580 kg; CoM 0.5002 L from the vertex = 0.11950 m above C7;
                   r_sag/trans/long = 0.303/0.315/0.261 L.  Body origin = "head" site = centre of the 0.1 m head sphere,
                   whose top (vertex) is the stature 1.75 m; neck_pitch joint placed at C7 with joint pos. -->
              <body name="head" pos="0 0 0.1391">
                <inertial pos="0 0 -0.0195978" mass="4.858" diaginertia="0.0254978 0.0275574 0.018919"/>
                <joint name="neck_pitch" class="neck" axis="0 1 0" pos="0 0 -0.1391" range="-0.7 0.9" actuatorfrcrange="-20 20" user="8"/>
                <site name="head" pos="0 0 0" size="0.01"/>
                <geom name="head_col" class="collision" type="sphere" size="0.1"/>
                <geom name="head_vis" class="visual" type="sphere" size="0.1" rgba="0.93 0.78 0.65 1"/>
                <geom name="neck_vis" class="visual" type="capsule" fromto="0 0 -0.1391 0 0 -0.06" size="0.05" rgba="0.93 0.78 0.65 1"/>
                <geom name="l_eye_vis" class="visual" type="sphere" pos="0.088 0.035 0.02" size="0.015" rgba="0.05 0.05 0.08 1"/>
                <geom name="r_eye_vis" class="visual" type="sphere" pos="0.088 -0.035 0.02" size="0.015" rgba="0.05 0.05 0.08 1"/>
                <geom name="nose_vis" class="visual" type="sphere" pos="0.1 0 -0.01" size="0.015" rgba="0.93 0.78 0.65 1"/>
              </body>
            </body>
            <body name="l_shoulder_pitch_link" pos="0 0.2 0.0107329">
              <!-- connector (no anatomical segment); body origin = shoulder joint centre -->
              <inertial pos="0 0 0" mass="0.05" diaginertia="1.8e-05 1.8e-05 1.8e-05"/>
              <joint name="l_shoulder_pitch" class="shoulder" axis="0 1 0" range="-3 0.9" actuatorfrcrange="-100 100" user="10"/>
              <geom name="l_shoulder_vis" class="visual" type="sphere" size="0.055" rgba="0.55 0.55 0.58 1"/>
              <body name="l_shoulder_roll_link">
                <!-- connector (no anatomical segment) -->
                <inertial pos="0 0 0" mass="0.05" diaginertia="1.8e-05 1.8e-05 1.8e-05"/>
                <joint name="l_shoulder_roll" class="shoulder" axis="1 0 0" range="-0.5 3" actuatorfrcrange="-100 100" user="10"/>
                <body name="l_upper_arm">
                  <!-- UPPER ARM (de Leva SJC-EJC): L = 281.7 mm x K = 0.2773 m; m = 0.0271 x 70 kg = 1.8970 kg;
                       CoM 0.5772 L = 0.16006 m below the shoulder joint centre; r_sag/trans/long = 0.285/0.269/0.158 L -->
                  <inertial pos="0 0 -0.160058" mass="1.897" diaginertia="0.0118483 0.0105553 0.00364151"/>
                  <joint name="l_shoulder_yaw" class="shoulder" axis="0 0 1" range="-1.5 1.5" actuatorfrcrange="-80 80" user="10"/>
                  <geom name="l_upper_arm_col" class="collision" type="capsule" fromto="0 0 0 0 0 -0.24" size="0.04"/>
                  <geom name="l_upper_arm_vis" class="visual" type="capsule" fromto="0 0 -0.02 0 0 -0.25" size="0.042" rgba="0.90 0.55 0.15 1"/>
                  <body name="l_forearm" pos="0 0 -0.2773">
                    <!-- FOREARM (de Leva EJC-WJC): L = 268.9 mm x K = 0.2647 m; m = 0.0162 x 70 kg = 1.1340 kg;
                         CoM 0.4574 L = 0.12107 m below the elbow joint centre; r_sag/trans/long = 0.276/0.265/0.121 L -->
                    <inertial pos="0 0 -0.121074" mass="1.134" diaginertia="0.00605256 0.00557972 0.0011633"/>
                    <joint name="l_elbow" class="elbow" axis="0 1 0" range="-2.5 0.05" actuatorfrcrange="-60 60" user="10"/>
                    <geom name="l_elbow_vis" class="visual" type="sphere" size="0.042" rgba="0.55 0.55 0.58 1"/>
                    <geom name="l_forearm_col" class="collision" type="capsule" fromto="0 0 -0.03 0 0 -0.245" size="0.035"/>
                    <geom name="l_forearm_vis" class="visual" type="capsule" fromto="0 0 -0.02 0 0 -0.25" size="0.036" rgba="0.95 0.70 0.30 1"/>
                    <body name="l_wrist_yaw_link" pos="0 0 -0.2647">
                      <!-- connector (no anatomical segment); origin = wrist joint centre -->
                      <inertial pos="0 0 0" mass="0.05" diaginertia="1.8e-05 1.8e-05 1.8e-05"/>
                      <joint name="l_wrist_yaw" class="wrist" axis="0 0 1" range="-1.5 1.5" actuatorfrcrange="-20 20" user="12"/>
                      <body name="l_wrist_pitch_link">
                        <!-- connector (no anatomical segment) -->
                        <inertial pos="0 0 0" mass="0.05" diaginertia="1.8e-05 1.8e-05 1.8e-05"/>
                        <joint name="l_wrist_pitch" class="wrist" axis="0 1 0" range="-0.4 0.7" actuatorfrcrange="-20 20" user="12"/>
                        <body name="l_hand" pos="0 -0.02 -0.0670315" quat="0.70710678 0.70710678 0 0">
                          <!-- HAND (de Leva WJC-MET3): L = 86.2 mm x K = 0.08485 m; m = 0.0061 x 70 kg = 0.4270 kg;
                               CoM 0.79 L = 0.06703 m from the wrist joint centre along the hand, on the hand mid-plane.
                               Body frame = "l_hand" site = palm centre on the palm surface (0.02 m medial of the wrist axis,
                               level with the hand CoM), x forward (thumb side), z OUT OF THE PALM, y = z cross x; in the neutral pose the palm faces
                               -y (towards the left thigh).  Hand axes: x = across the palm (de Leva transverse, 0.513 L), y = long axis (0.401 L),
                               z = palm normal (de Leva sagittal: normal to the palm in the anatomical position, 0.628 L).
                               Grasp a ~0.03 m ladder rung with the rung axis along hand x, rung centre ~0.015 m along +z from the site;
                               touch a window with the site on the glass and z along the inward normal. -->
                          <inertial pos="0 0 -0.02" mass="0.427" diaginertia="0.000809033 0.000494334 0.00121241"/>
                          <joint name="l_wrist_roll" class="wrist" axis="1 0 0" pos="0 0.0670315 -0.02" range="-1.4 1.2" actuatorfrcrange="-20 20" user="12"/>
                          <site name="l_hand" pos="0 0 0" size="0.01"/>
                          <geom name="l_hand_col" class="grip" type="capsule" fromto="0 0.035 -0.02 0 -0.1 -0.02" size="0.02"/>
                          <geom name="l_palm_vis" class="visual" type="box" pos="0 0.012 -0.015" size="0.042 0.05 0.015" rgba="0.93 0.78 0.65 1"/>
                          <geom name="l_fingers_vis" class="visual" type="box" pos="0 -0.075 -0.012" size="0.04 0.045 0.011" rgba="0.93 0.78 0.65 1"/>
                          <geom name="l_thumb_vis" class="visual" type="capsule" fromto="0.04 0.01 -0.012 0.06 -0.04 -0.005" size="0.011" rgba="0.93 0.78 0.65 1"/>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
            <body name="r_shoulder_pitch_link" pos="0 -0.2 0.0107329">
              <!-- connector (no anatomical segment); body origin = shoulder joint centre -->
              <inertial pos="0 0 0" mass="0.05" diaginertia="1.8e-05 1.8e-05 1.8e-05"/>
              <joint name="r_shoulder_pitch" class="shoulder" axis="0 1 0" range="-3 0.9" actuatorfrcrange="-100 100" user="10"/>
              <geom name="r_shoulder_vis" class="visual" type="sphere" size="0.055" rgba="0.55 0.55 0.58 1"/>
              <body name="r_shoulder_roll_link">
                <!-- connector (no anatomical segment) -->
                <inertial pos="0 0 0" mass="0.05" diaginertia="1.8e-05 1.8e-05 1.8e-05"/>
                <joint name="r_shoulder_roll" class="shoulder" axis="1 0 0" range="-3 0.5" actuatorfrcrange="-100 100" user="10"/>
                <body name="r_upper_arm">
                  <!-- UPPER ARM (de Leva SJC-EJC): L = 281.7 mm x K = 0.2773 m; m = 0.0271 x 70 kg = 1.8970 kg;
                       CoM 0.5772 L = 0.16006 m below the shoulder joint centre; r_sag/trans/long = 0.285/0.269/0.158 L -->
                  <inertial pos="0 0 -0.160058" mass="1.897" diaginertia="0.0118483 0.0105553 0.00364151"/>
                  <joint name="r_shoulder_yaw" class="shoulder" axis="0 0 1" range="-1.5 1.5" actuatorfrcrange="-80 80" user="10"/>
                  <geom name="r_upper_arm_col" class="collision" type="capsule" fromto="0 0 0 0 0 -0.24" size="0.04"/>
                  <geom name="r_upper_arm_vis" class="visual" type="capsule" fromto="0 0 -0.02 0 0 -0.25" size="0.042" rgba="0.90 0.55 0.15 1"/>
                  <body name="r_forearm" pos="0 0 -0.2773">
                    <!-- FOREARM (de Leva EJC-WJC): L = 268.9 mm x K = 0.2647 m; m = 0.0162 x 70 kg = 1.1340 kg;
                         CoM 0.4574 L = 0.12107 m below the elbow joint centre; r_sag/trans/long = 0.276/0.265/0.121 L -->
                    <inertial pos="0 0 -0.121074" mass="1.134" diaginertia="0.00605256 0.00557972 0.0011633"/>
                    <joint name="r_elbow" class="elbow" axis="0 1 0" range="-2.5 0.05" actuatorfrcrange="-60 60" user="10"/>
                    <geom name="r_elbow_vis" class="visual" type="sphere" size="0.042" rgba="0.55 0.55 0.58 1"/>
                    <geom name="r_forearm_col" class="collision" type="capsule" fromto="0 0 -0.03 0 0 -0.245" size="0.035"/>
                    <geom name="r_forearm_vis" class="visual" type="capsule" fromto="0 0 -0.02 0 0 -0.25" size="0.036" rgba="0.95 0.70 0.30 1"/>
                    <body name="r_wrist_yaw_link" pos="0 0 -0.2647">
                      <!-- connector (no anatomical segment); origin = wrist joint centre -->
                      <inertial pos="0 0 0" mass="0.05" diaginertia="1.8e-05 1.8e-05 1.8e-05"/>
                      <joint name="r_wrist_yaw" class="wrist" axis="0 0 1" range="-1.5 1.5" actuatorfrcrange="-20 20" user="12"/>
                      <body name="r_wrist_pitch_link">
                        <!-- connector (no anatomical segment) -->
                        <inertial pos="0 0 0" mass="0.05" diaginertia="1.8e-05 1.8e-05 1.8e-05"/>
                        <joint name="r_wrist_pitch" class="wrist" axis="0 1 0" range="-0.4 0.7" actuatorfrcrange="-20 20" user="12"/>
                        <body name="r_hand" pos="0 0.02 -0.0670315" quat="0.70710678 -0.70710678 0 0">
                          <!-- HAND (de Leva WJC-MET3): L = 86.2 mm x K = 0.08485 m; m = 0.0061 x 70 kg = 0.4270 kg;
                               CoM 0.79 L = 0.06703 m from the wrist joint centre along the hand, on the hand mid-plane.
                               Body frame = "r_hand" site = palm centre on the palm surface (0.02 m medial of the wrist axis,
                               level with the hand CoM), x forward (thumb side), z OUT OF THE PALM, y = z cross x; in the neutral pose the palm faces
                               +y (towards the right thigh).  Hand axes: x = across the palm (de Leva transverse, 0.513 L), y = long axis (0.401 L),
                               z = palm normal (de Leva sagittal: normal to the palm in the anatomical position, 0.628 L).
                               Grasp a ~0.03 m ladder rung with the rung axis along hand x, rung centre ~0.015 m along +z from the site;
                               touch a window with the site on the glass and z along the inward normal. -->
                          <inertial pos="0 0 -0.02" mass="0.427" diaginertia="0.000809033 0.000494334 0.00121241"/>
                          <joint name="r_wrist_roll" class="wrist" axis="1 0 0" pos="0 -0.0670315 -0.02" range="-1.2 1.4" actuatorfrcrange="-20 20" user="12"/>
                          <site name="r_hand" pos="0 0 0" size="0.01"/>
                          <geom name="r_hand_col" class="grip" type="capsule" fromto="0 -0.035 -0.02 0 0.1 -0.02" size="0.02"/>
                          <!-- a wiping sponge held on the palm: a ball centred at the palm site, 0.035 m proud of
                               the hand, so its contact with a surface is one point straight below the site whatever the
                               palm's tilt (up to 19 degrees towards the fingers, 50 towards the wrist, before the hand's
                               capsule touches).  contype 2: it
                               touches only what it is paired with explicitly (the simulator pairs it with compliant
                               scenery, e.g. a window), never the robot's own body or the rigid floor. -->
                          <geom name="r_sponge" type="sphere" size="0.035" contype="2" conaffinity="2" group="3"
                                friction="0.3 0.005 0.0001" rgba="0.9 0.2 0.2 0.35"/>
                          <geom name="r_sponge_vis" class="visual" type="sphere" size="0.035" rgba="0.95 0.85 0.2 1"/>
                          <geom name="r_palm_vis" class="visual" type="box" pos="0 -0.012 -0.015" size="0.042 0.05 0.015" rgba="0.93 0.78 0.65 1"/>
                          <geom name="r_fingers_vis" class="visual" type="box" pos="0 0.075 -0.012" size="0.04 0.045 0.011" rgba="0.93 0.78 0.65 1"/>
                          <geom name="r_thumb_vis" class="visual" type="capsule" fromto="0.04 -0.01 -0.012 0.06 0.04 -0.005" size="0.011" rgba="0.93 0.78 0.65 1"/>
                        </body>
                      </body>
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

  <contact>
    <!-- pairs that touch at the joint in every pose (their parent-child relation passes through
         geometry-less connector bodies, so MuJoCo's parent filter does not catch them) -->
    <exclude body1="pelvis" body2="l_thigh"/>
    <exclude body1="pelvis" body2="r_thigh"/>
    <exclude body1="l_shin" body2="l_foot"/>
    <exclude body1="r_shin" body2="r_foot"/>
    <exclude body1="pelvis" body2="abdomen"/>
    <exclude body1="pelvis" body2="torso"/>
    <exclude body1="torso" body2="head"/>
    <exclude body1="l_forearm" body2="l_hand"/>
    <exclude body1="r_forearm" body2="r_hand"/>
  </contact>

  <actuator>
    <!-- one torque motor per actuated joint, gear 1, ctrlrange = the joint's actuatorfrcrange,
         in the depth-first order of the joints in this file -->
    <motor name="l_hip_yaw" joint="l_hip_yaw" gear="1" ctrlrange="-200 200"/>
    <motor name="l_hip_roll" joint="l_hip_roll" gear="1" ctrlrange="-250 250"/>
    <motor name="l_hip_pitch" joint="l_hip_pitch" gear="1" ctrlrange="-250 250"/>
    <motor name="l_knee" joint="l_knee" gear="1" ctrlrange="-300 300"/>
    <motor name="l_ankle_pitch" joint="l_ankle_pitch" gear="1" ctrlrange="-150 150"/>
    <motor name="l_ankle_roll" joint="l_ankle_roll" gear="1" ctrlrange="-150 150"/>
    <motor name="r_hip_yaw" joint="r_hip_yaw" gear="1" ctrlrange="-200 200"/>
    <motor name="r_hip_roll" joint="r_hip_roll" gear="1" ctrlrange="-250 250"/>
    <motor name="r_hip_pitch" joint="r_hip_pitch" gear="1" ctrlrange="-250 250"/>
    <motor name="r_knee" joint="r_knee" gear="1" ctrlrange="-300 300"/>
    <motor name="r_ankle_pitch" joint="r_ankle_pitch" gear="1" ctrlrange="-150 150"/>
    <motor name="r_ankle_roll" joint="r_ankle_roll" gear="1" ctrlrange="-150 150"/>
    <motor name="waist_yaw" joint="waist_yaw" gear="1" ctrlrange="-150 150"/>
    <motor name="waist_roll" joint="waist_roll" gear="1" ctrlrange="-150 150"/>
    <motor name="waist_pitch" joint="waist_pitch" gear="1" ctrlrange="-150 150"/>
    <motor name="neck_yaw" joint="neck_yaw" gear="1" ctrlrange="-20 20"/>
    <motor name="neck_pitch" joint="neck_pitch" gear="1" ctrlrange="-20 20"/>
    <motor name="l_shoulder_pitch" joint="l_shoulder_pitch" gear="1" ctrlrange="-100 100"/>
    <motor name="l_shoulder_roll" joint="l_shoulder_roll" gear="1" ctrlrange="-100 100"/>
    <motor name="l_shoulder_yaw" joint="l_shoulder_yaw" gear="1" ctrlrange="-80 80"/>
    <motor name="l_elbow" joint="l_elbow" gear="1" ctrlrange="-60 60"/>
    <motor name="l_wrist_yaw" joint="l_wrist_yaw" gear="1" ctrlrange="-20 20"/>
    <motor name="l_wrist_pitch" joint="l_wrist_pitch" gear="1" ctrlrange="-20 20"/>
    <motor name="l_wrist_roll" joint="l_wrist_roll" gear="1" ctrlrange="-20 20"/>
    <motor name="r_shoulder_pitch" joint="r_shoulder_pitch" gear="1" ctrlrange="-100 100"/>
    <motor name="r_shoulder_roll" joint="r_shoulder_roll" gear="1" ctrlrange="-100 100"/>
    <motor name="r_shoulder_yaw" joint="r_shoulder_yaw" gear="1" ctrlrange="-80 80"/>
    <motor name="r_elbow" joint="r_elbow" gear="1" ctrlrange="-60 60"/>
    <motor name="r_wrist_yaw" joint="r_wrist_yaw" gear="1" ctrlrange="-20 20"/>
    <motor name="r_wrist_pitch" joint="r_wrist_pitch" gear="1" ctrlrange="-20 20"/>
    <motor name="r_wrist_roll" joint="r_wrist_roll" gear="1" ctrlrange="-20 20"/>
  </actuator>
</mujoco>
