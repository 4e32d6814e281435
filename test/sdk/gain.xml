<?xml version="1.0"?>
<!-- deploy/pendulum_hold.xml with the out-of-tree `gain` component between the PD controller
     and the plant: with gain 1 it records what pendulum_hold records. -->
<deployment name="pendulum_gain" period="0.001" mode="lockstep" duration="5">
  <process name="sim">
    <component name="plant" plugin="simbody_pendulum">
      <param name="links" value="2"/>
      <param name="initial_position" value="1.0 -0.5"/>
      <param name="damping" value="0.05"/>
    </component>
  </process>
  <process name="control">
    <component name="controller" plugin="joint_pd">
      <param name="joints" value="2"/>
      <param name="kp" value="200"/>
      <param name="kd" value="20"/>
      <param name="posture" value="0.6 0.3"/>
      <remap port="joint_command" topic="joint_command_raw"/>
    </component>
    <component name="amplifier" plugin="gain">
      <param name="gain" value="1"/>
    </component>
  </process>
</deployment>
