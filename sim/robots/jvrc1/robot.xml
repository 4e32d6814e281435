<?xml version="1.0"?>
<!-- JVRC-1 (AIST/LIRMM, BSD-2) as foothold's components see it: its URDF is not part of this
     repository (../shared beside the checkout); the feet, the waist, the sole (the URDF's feet
     are meshes: a 0.22 m x 0.12 m box 0.1 m below the ankle, estimated from the foot link's
     inertia) and the half-sitting posture are ours (README.md). -->
<robot_description urdf="../../../../shared/robots/jvrc1/jvrc1.urdf">
  <feet right="R_ANKLE_P_S" left="L_ANKLE_P_S"/>
  <waist link="PELVIS_S"/>
  <sole centre="0.02 0 -0.09" size="0.22 0.12 0.02"/>
  <posture file="half_sitting.txt"/>
</robot_description>
