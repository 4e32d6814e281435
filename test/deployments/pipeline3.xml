<?xml version="1.0"?>
<!-- Test pipeline over three processes: plant | controller | safety limiter. -->
<deployment name="pipeline3" period="0.001" mode="lockstep" duration="1.0" root="../..">
  <process name="sim">
    <component name="plant" plugin="simbody_pendulum">
      <param name="links" value="3"/>
      <param name="initial_position" value="0.8 -0.4 0.2"/>
    </component>
  </process>
  <process name="control">
    <component name="controller" plugin="joint_pd">
      <param name="joints" value="3"/>
      <param name="kp" value="150"/>
      <param name="kd" value="15"/>
      <param name="posture" value="0.5 0.2 0.1"/>
      <remap port="joint_command" topic="joint_command_raw"/>
    </component>
  </process>
  <process name="safety">
    <component name="limiter" plugin="effort_limiter">
      <param name="effort_limit" value="40"/>
      <param name="rate_limit" value="20000"/>
    </component>
  </process>
</deployment>
