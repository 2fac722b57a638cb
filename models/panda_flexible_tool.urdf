<?xml version="1.0" encoding="utf-8"?>
<!--
  The Franka Emika Panda with a long flexible tool on its flange: a pinflex overlay,
  hand-written (no parameter table).

  The robot itself is example-robot-data's panda_description/urdf/panda.urdf, read where that
  package installs it (pip install "pinflex[robots]"), never copied here; this file only states
  what pinflex changes (see pinflex.model.overlay):

  - the hand and its two prismatic fingers are removed (<remove link="panda_hand"/>: the hand,
    panda_hand_tcp, both fingers and their joints), so that only the 7 revolute joints remain;
  - the tool, a link of its own, is mounted on the flange panda_link8 (0.107 m along z of
    panda_link7) at its origin by a fixed joint. It is an Al 6061-T6 tube of 20/16 mm
    (E = 68.9 GPa, G = 26.0 GPa, rho = 2700 kg/m^3), L = 0.8 m along its z axis
    (docs/design/spatial_links.md, section 2.3): EI = 319.49 N m^2 in both planes,
    GJ = 241.12 N m^2, rho A = 0.30536 kg/m, rho I_p = 2.5040e-5 kg m;
  - the payload, a 0.5 kg cylinder of radius 0.03 m and height 0.05 m centred on the tool's tip,
    is the link tool_payload on a fixed joint at (0, 0, 0.8) of the tool: inertia
    m (3 r^2 + h^2) / 12 = 2.1667e-4 kg m^2 about its two lateral axes, m r^2 / 2 = 2.25e-4 about
    the tool's axis.

  The tool's <inertial> is the tube alone: mass rho A L = 0.2443 kg at (0, 0, L/2), inertia
  rho A L^3 / 12 about x and y and rho I_p L about z, written to 17 digits so that pinflex's
  rigid remainder (the inertial less the beam's line mass) is nothing and no remainder link is
  made (tip_fraction does not matter). Torsion is rigid: its first mode, 181.5 Hz, is 20 times
  the first bending mode (9.2 Hz) and barely excited by a centred payload.
-->
<robot name="panda_flexible_tool">
  <pinflex version="2">
    <base package="example-robot-data" urdf="panda_description/urdf/panda.urdf"/>
    <remove link="panda_hand"/>
    <flexible_link link="tool" length="0.8" axis="z" deflection="x" modes="2" modes_2="2"
                   torsion_modes="0" damping_ratio="0.01">
      <section shape="tube" outer_diameter="0.020" inner_diameter="0.016"
               youngs_modulus="68.9e9" shear_modulus="26.0e9" density="2700"/>
      <payload link="tool_payload"/>
    </flexible_link>
    <gravity xyz="0 0 -9.81"/>
  </pinflex>
  <material name="tool_grey">
    <color rgba="0.75 0.75 0.78 1.0"/>
  </material>
  <link name="tool">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0.4"/>
      <mass value="0.24429024474314237"/>
      <inertia ixx="0.013028813052967594" ixy="0" ixz="0" iyy="0.013028813052967594" iyz="0"
               izz="2.0031800068937667e-05"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0.4"/>
      <geometry>
        <cylinder length="0.8" radius="0.01"/>
      </geometry>
      <material name="tool_grey"/>
    </visual>
  </link>
  <joint name="tool_mount" type="fixed">
    <parent link="panda_link8"/>
    <child link="tool"/>
    <origin rpy="0 0 0" xyz="0 0 0"/>
  </joint>
  <link name="tool_payload">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="2.1666666666666666e-04" ixy="0" ixz="0" iyy="2.1666666666666666e-04"
               iyz="0" izz="2.25e-04"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0"/>
      <geometry>
        <cylinder length="0.05" radius="0.03"/>
      </geometry>
      <material name="tool_grey"/>
    </visual>
  </link>
  <joint name="tool_payload_mount" type="fixed">
    <parent link="tool"/>
    <child link="tool_payload"/>
    <origin rpy="0 0 0" xyz="0 0 0.8"/>
  </joint>
</robot>
