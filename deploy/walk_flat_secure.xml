<?xml version="1.0"?>
<!-- deploy/walk_flat.xml with DDS Security: every participant (the sim and control processes,
     and the foothold tools run with security build/security/walk_flat_secure) authenticates
     with a certificate of the deployment's CA, is granted its topics by signed permissions,
     and encrypts discovery and data. Run as is, it creates test credentials under build/
     when they are missing (foothold security init makes them for a CA of your own). A
     participant without them sees no topic of the domain and cannot command the robot. -->
<deployment name="walk_flat_secure" period="0.001" mode="lockstep" duration="26" root=".."
            xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
            xsi:noNamespaceSchemaLocation="deployment.xsd">
  <!-- Recordings (the record option of foothold run) keep the plant's state at every tick, the
       controller's topics at 100 Hz and the HQP problem at 10 Hz: every sample of the walk
       would be ~0.6 GB (floating-point samples compress about 1.2x), this is ~37 MB.
       The record-all option ignores it. -->
  <record every="10">
    <topic name="robot_state" every="1"/>
    <topic name="hqp_problem" every="100"/>
  </record>
  <security dir="build/security/walk_flat_secure" create="true"/>
  <process name="sim">
    <component name="plant" plugin="simbody_plant">
      <param name="robot" value="sim/robots/hrp2/robot.xml"/>
      <param name="scene" value="sim/scenes/flat.xml"/>
      <param name="fall_height" value="0.45"/>
      <!-- 5 x 3 contact points per sole (corners included): obstacles smaller than the sole
           touch it where they are, not only at its corners. -->
      <param name="sole_grid" value="5 3"/>
    </component>
  </process>
  <process name="control">
    <component name="script" plugin="walking_script">
      <param name="schedule" value="1.0 0.1 0 0; 21.0 0.1 0 0.1"/>
    </component>
    <component name="pattern_generator" plugin="herdt_pattern_generator">
      <param name="robot" value="sim/robots/hrp2/robot.xml"/>
    </component>
    <component name="detector" plugin="fcl_contact_detector">
      <param name="robot" value="sim/robots/hrp2/robot.xml"/>
      <param name="sole_grid" value="5 3"/>
      <param name="scene" value="sim/scenes/flat.xml"/>
    </component>
    <!-- The controller's model has the plant's rotor inertias and joint damping (both read
         them from the URDF), so the torques of eq. (8) realise the accelerations it plans. -->
    <component name="stack" plugin="dynamic_task_stack">
      <param name="robot" value="sim/robots/hrp2/robot.xml"/>
    </component>
    <component name="solver" plugin="hqp_hcod"/>
    <component name="recorder" plugin="walk_recorder">
      <param name="output" value="build/walk_flat_secure"/>
      <param name="duration_hint" value="26"/>
    </component>
  </process>
</deployment>
