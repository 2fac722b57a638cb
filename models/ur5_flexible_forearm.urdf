<?xml version="1.0" encoding="utf-8"?>
<!--
  The UR5 with a flexible forearm: a pinflex overlay, hand-written (no parameter table).

  The robot itself is example-robot-data's ur_description/urdf/ur5_robot.urdf, read where that
  package installs it (pip install "pinflex[robots]"), never copied here; this file only states
  what pinflex adds (see pinflex.model.overlay). Nothing is removed or added to its links.

  The forearm (forearm_link, the child of elbow_joint) is a CFRP tube of 40/36 mm, a
  [0_2/+-45]s T300/5208 laminate (docs/design/spatial_links.md, section 2.2), running
  L = 0.39225 m along its frame's z axis: wrist_1_joint sits at (0, 0, 0.39225) of forearm_link
  in the base URDF. Its plane-1 deflection is along x (e1 = x, e2 = z x x = y).

  Section, as that table gives it: EI = 4493.5 N m^2 in both planes, GJ = 2323.3 N m^2,
  rho A = 0.382018 kg/m, rho I_p = 1.38290e-4 kg m. (The material form, shape="tube"
  outer_diameter="0.040" inner_diameter="0.036" youngs_modulus="1.04e11"
  shear_modulus="2.69e10" density="1600", gives EI 0.02 % and GJ 0.07 % higher: the laminate's
  moduli are rounded there.)

  The forearm's <inertial> in the base URDF (2.275 kg, centre of mass at z = 0.25) is the whole
  link: pinflex keeps the tube's line mass (0.150 kg) as the beam and moves the rest, the rigid
  remainder (the motor housings at both ends, cables), onto fixed child links: half its mass at
  the tube's tip (the wrist-side housing), the rest at its root (the elbow-side housing), as
  <rigid_remainder tip_fraction="0.5"/> says.

  The base URDF's wrist inertias are kept as they are, although they are about 100 times too
  large (a cylinder radius of 0.6 m typed for 0.06 m); with them the tube's first bending
  frequencies are about 22 to 29 Hz instead of 44 to 45 Hz (docs/design/spatial_links.md,
  sections 2.2 and 4). They are not corrected here.

  The arm's tip is tool0, the frame of the UR controller's all-zeros TCP, on wrist_3_link.
-->
<robot name="ur5_flexible_forearm">
  <pinflex version="2">
    <base package="example-robot-data" urdf="ur_description/urdf/ur5_robot.urdf"/>
    <flexible_link link="forearm_link" length="0.39225" axis="z" deflection="x" modes="2"
                   modes_2="2" torsion_modes="1" damping_ratio="0.01">
      <section flexural_rigidity="4493.5" flexural_rigidity_2="4493.5"
               torsional_rigidity="2323.3" mass_per_length="0.382018"
               polar_inertia_per_length="1.38290e-4"/>
      <rigid_remainder tip_fraction="0.5"/>
    </flexible_link>
    <tip link="tool0" xyz="0 0 0"/>
    <gravity xyz="0 0 -9.81"/>
  </pinflex>
</robot>
