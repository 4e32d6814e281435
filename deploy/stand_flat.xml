<?xml version="1.0"?>
<!-- The HRP-2-class humanoid standing on flat ground for 10 s: the Simbody plant starts in the
     half-sitting posture with the feet exactly on the ground, and the joint PD controller holds
     that posture. Joint order (the robot model's): CHEST_JOINT0-1, HEAD_JOINT0-1,
     LARM_JOINT0-6, RARM_JOINT0-6, LLEG_JOINT0-5, RLEG_JOINT0-5. Gains are per joint, sized to
     the joint inertias (link + reflected rotor) so that the 1 kHz PD loop (zero-order hold)
     stays stable with a foot in the air: kd * period stays well below the joint's inertia. -->
<deployment name="stand_flat" period="0.001" mode="lockstep" duration="10" root=".."
            xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
            xsi:noNamespaceSchemaLocation="deployment.xsd">
  <process name="sim">
    <component name="plant" plugin="simbody_plant">
      <param name="robot" value="sim/robots/hrp2/robot.xml"/>
      <param name="scene" value="sim/scenes/flat.xml"/>
      <!-- Reflected rotor inertias and joint damping: the URDF's (its transmissions and
           <dynamics damping>; geared actuators, HRP-2 class: sim/robots/hrp2/README.md). -->
      <param name="fall_height" value="0.45"/>
    </component>
  </process>
  <process name="control">
    <component name="controller" plugin="joint_pd">
      <param name="joints" value="30"/>
      <!--                  chest     head    left arm (sh p, r, y, elbow, wr y, wr p, grip)   right arm                        left leg (hip y, r, p, knee, ank p, r)  right leg -->
      <param name="posture" value="0 0       0 0     0.261799 0.174533 0 -0.523599 0 0 0         0.261799 -0.174533 0 -0.523599 0 0 0   0 0 -0.453786 0.872665 -0.418879 0      0 0 -0.453786 0.872665 -0.418879 0"/>
      <param name="kp" value="3000 3000  100 100  400 400 150 200 10 20 5   400 400 150 200 10 20 5   2000 5000 5000 5000 1500 1500   2000 5000 5000 5000 1500 1500"/>
      <param name="kd" value="40 60      2 2      8 8 3 3 0.2 0.4 0.1      8 8 3 3 0.2 0.4 0.1      15 60 60 60 100 100   15 60 60 60 100 100"/>
      <param name="effort_limit" value="1000"/>
    </component>
  </process>
</deployment>
