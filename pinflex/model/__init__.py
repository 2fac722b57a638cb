"""The arm: the assumed-mode beam, the URDF and its <pinflex> element, the flexible arm on
Pinocchio, simulation."""
