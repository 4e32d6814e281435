<?xml version="1.0"?>
<!-- HRP-2 as foothold's components see it (model/robot_description.hpp): the URDF (links,
     inertias, limits, joint damping, rotor inertias), the feet and the waist, and the
     half-sitting posture it starts in. The soles are the feet's URDF collision boxes. -->
<robot_description urdf="hrp2.urdf">
  <feet right="RLEG_LINK5" left="LLEG_LINK5"/>
  <waist link="BODY"/>
  <posture file="half_sitting.txt"/>
</robot_description>
