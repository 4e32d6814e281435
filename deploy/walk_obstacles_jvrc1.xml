<?xml version="1.0"?>
<!-- The obstacle course of walk_obstacles.xml (2 m straight at 0.1 m/s, then a slight left
     turn, over seeded random obstacles) with another robot: JVRC-1 (AIST/LIRMM, BSD-2), read
     from ../shared/robots/jvrc1/jvrc1.urdf (not part of this repository: this deployment
     needs it). Same components, code and walking set-up as walk_obstacles.xml (step height
     7 cm, CoM gain 20); the robot's own numbers are those of walk_flat_jvrc1.xml. Its feet,
     sole and posture are in sim/robots/jvrc1/robot.xml (the URDF has mesh feet: the sole is
     our estimate), from which the pattern generator takes its sole, stance and CoM height; it
     has no rotor data, so every joint gets 0.1 kg m^2 of reflected inertia. -->
<deployment name="walk_obstacles_jvrc1" period="0.001" mode="lockstep" duration="26" root=".."
            xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
            xsi:noNamespaceSchemaLocation="deployment.xsd">
  <!-- Recordings (the record option of foothold run) keep the plant's state at every tick, the
       controller's topics at 100 Hz and the HQP problem at 10 Hz: every sample of the walk
       would be ~0.6 GB (floating-point samples compress about 1.2x), this is ~37 MB.
       The record-all option ignores it. -->
  <!-- The obstacles' seed (plant and detector) and the HQP solver, as in walk_obstacles.xml. -->
  <arg name="seed" value="1"/>
  <arg name="solver" value="hqp_hcod"/>
  <record every="10">
    <topic name="robot_state" every="1"/>
    <topic name="hqp_problem" every="100"/>
  </record>
  <process name="sim">
    <component name="plant" plugin="simbody_plant">
      <param name="robot" value="sim/robots/jvrc1/robot.xml"/>
      <param name="scene" value="sim/scenes/random_obstacles.xml"/>
      <param name="scene_seed" value="$(seed)"/>
      <param name="sole_grid" value="5 3"/>
      <param name="rotor_inertia" value="0.1"/>
      <param name="joint_damping" value="1"/>
      <param name="fall_height" value="0.4"/>
    </component>
  </process>
  <process name="control">
    <component name="script" plugin="walking_script">
      <param name="schedule" value="1.0 0.1 0 0; 21.0 0.1 0 0.1"/>
    </component>
    <component name="pattern_generator" plugin="herdt_pattern_generator">
      <param name="robot" value="sim/robots/jvrc1/robot.xml"/>
      <param name="step_height" value="0.07"/>
    </component>
    <component name="detector" plugin="fcl_contact_detector">
      <param name="robot" value="sim/robots/jvrc1/robot.xml"/>
      <param name="sole_grid" value="5 3"/>
      <param name="scene" value="sim/scenes/random_obstacles.xml"/>
      <param name="scene_seed" value="$(seed)"/>
    </component>
    <component name="stack" plugin="dynamic_task_stack">
      <param name="step_height" value="0.07"/>
      <param name="kp_com" value="20"/>
      <param name="robot" value="sim/robots/jvrc1/robot.xml"/>
      <param name="rotor_inertia" value="0.1"/>
      <param name="joint_damping" value="1"/>
    </component>
    <component name="solver" plugin="$(solver)"/>
    <component name="recorder" plugin="walk_recorder">
      <param name="output" value="build/walk_obstacles_jvrc1"/>
      <param name="duration_hint" value="26"/>
    </component>
  </process>
</deployment>
