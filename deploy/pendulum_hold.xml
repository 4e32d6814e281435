<?xml version="1.0"?>
<!-- The default deployment until the walking demo exists: a 2-link pendulum simulated by
     Simbody, released at 1.0 / -0.5 rad and brought to a held posture by a joint PD
     controller. Plant and controller talk through the robot_state and joint_command topics;
     the plant reads the command of the previous tick (delay 1). -->
<deployment name="pendulum_hold" period="0.001" mode="lockstep" duration="5" root=".."
            xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
            xsi:noNamespaceSchemaLocation="deployment.xsd">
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
    </component>
  </process>
</deployment>
