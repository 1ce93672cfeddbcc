<!--
  Tool for puma560.xml: two rigid bars at 90 deg with round tips (thesis Sec. 4.4.1, Fig. 4.2:
  one tip on a horizontal table, the other on a vertical board).

  How it is used: the loader appends the children of this file's <worldbody> (the body `twobar` and
  the two tip sites) as children of the arm's body `flange`; all coordinates are in the FLANGE
  frame (origin on the PUMA tool flange, z = tool axis away from the wrist, axes of DH frame 6).
  The JR3 sensor occupies 0 <= z <= 0.025; the hub is bolted to its tool face.
  Geometry (choice for this library; the thesis gives no dimensions):
    hub: block 0.04 x 0.04 x 0.02 at z = 0.025..0.045, centre C = (0, 0, 0.035);
    table bar: rod r 0.006 along +z from C, sphere r 0.010 centred at (0, 0, 0.235) (0.20 m from C);
    board bar: rod r 0.006 along +x from C, sphere r 0.010 centred at (0.15, 0, 0.035).
  With the wrist pointing down (flange z = -world z) the table tip is the lowest point of the tool
  and touches a horizontal table below; the board tip sticks out horizontally along flange +x and
  touches a vertical board in front of the tool whose normal is -flange x (turn joint 6 to face
  it).  The board tip is 0.21 m above the table tip.
  Sites, defined like the probe tip (furthest point of the sphere along its bar, z axis along the
  bar, outward): `bar_table_tip` at (0, 0, 0.245), z = flange z; `bar_board_tip` at
  (0.16, 0, 0.035), z = flange x (quat = rotation of +pi/2 about y). `bar_table_centre` and
  `bar_board_centre`, the same axes at the spheres' centres: the multi-contact experiment's contact
  points (Ch. 4.4), since a sphere's centre moves along a surface's normal exactly as the sphere's
  point touching it, however the sphere turns.
  Masses (estimates): hub 0.06, aluminium rods 0.058 and 0.0397, steel spheres 0.033 each,
  total 0.2237 kg; explicit inertial = their composite (full tensor about the CoM).
  Only the two spheres collide (group 3); the rest is visual (group 1, contype = conaffinity = 0),
  matching Pinocchio's VISUAL / COLLISION split.
  The sites sit directly in <worldbody> (children of `flange` after composition), not in body
  `twobar`: Pinocchio 3.8 mis-places sites of a jointless body nested below another jointless body.
-->
<mujoco model="puma560_twobar">
  <worldbody>
    <body name="twobar" pos="0 0 0">
      <inertial pos="0.03721278 0 0.09172776" mass="0.2237"
                fullinertia="1.427935e-3 2.203043e-3 7.955068e-4 0 4.722302e-4 0"/>
      <geom name="twobar_hub_vis" type="box" pos="0 0 0.035" size="0.02 0.02 0.01"
            contype="0" conaffinity="0" group="1" rgba="0.15 0.15 0.15 1"/>
      <geom name="bar_table_rod_vis" type="cylinder" fromto="0 0 0.045 0 0 0.235" size="0.006"
            contype="0" conaffinity="0" group="1" rgba="0.6 0.6 0.62 1"/>
      <geom name="bar_table_sphere_vis" type="sphere" pos="0 0 0.235" size="0.01"
            contype="0" conaffinity="0" group="1" rgba="0.8 0.1 0.1 1"/>
      <geom name="bar_table_sphere_col" type="sphere" pos="0 0 0.235" size="0.01"
            contype="1" conaffinity="1" group="3"/>
      <geom name="bar_board_rod_vis" type="cylinder" fromto="0.02 0 0.035 0.15 0 0.035" size="0.006"
            contype="0" conaffinity="0" group="1" rgba="0.6 0.6 0.62 1"/>
      <geom name="bar_board_sphere_vis" type="sphere" pos="0.15 0 0.035" size="0.01"
            contype="0" conaffinity="0" group="1" rgba="0.1 0.3 0.8 1"/>
      <geom name="bar_board_sphere_col" type="sphere" pos="0.15 0 0.035" size="0.01"
            contype="1" conaffinity="1" group="3"/>
    </body>
    <site name="bar_table_tip" pos="0 0 0.245" size="0.004"/>
    <site name="bar_board_tip" pos="0.16 0 0.035" quat="1 0 1 0" size="0.004"/>
    <site name="bar_table_centre" pos="0 0 0.235" size="0.004"/>
    <site name="bar_board_centre" pos="0.15 0 0.035" quat="1 0 1 0" size="0.004"/>
  </worldbody>
</mujoco>
