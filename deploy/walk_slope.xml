<?xml version="1.0"?>
<!-- Walking up a slope, across a plateau and down again (sim/scenes/slope_10.xml, or
     slope_15.xml with set scene=sim/scenes/slope_15.xml), under the walking stack of tasks,
     straight ahead at 0.1 m/s. The pattern generator plans 3D footsteps on the scene: each
     step's height and tilt come from the terrain under its sole, the CoM height follows the
     feet, and the swing foot lands tilted as the ground.
       script (walking_command) -> pattern_generator (walking_reference)
       plant (robot_state) -> detector (detected_contacts)
       -> stack (hqp_problem, walking_status) -> solver (joint_command) -> plant -->
<deployment name="walk_slope" period="0.001" mode="lockstep" duration="30" root=".."
            xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
            xsi:noNamespaceSchemaLocation="deployment.xsd">
  <arg name="scene" value="sim/scenes/slope_10.xml"/>
  <arg name="solver" value="hqp_hcod"/>
  <arg name="velocity" value="0.1"/>
  <record every="10">
    <topic name="robot_state" every="1"/>
    <topic name="hqp_problem" every="100"/>
  </record>
  <process name="sim">
    <component name="plant" plugin="simbody_plant">
      <param name="robot" value="sim/robots/hrp2/robot.xml"/>
      <param name="scene" value="$(scene)"/>
      <param name="fall_height" value="0.45"/>
      <param name="sole_grid" value="5 3"/>
    </component>
  </process>
  <process name="control">
    <component name="script" plugin="walking_script">
      <param name="schedule" value="1.0 $(velocity) 0 0"/>
    </component>
    <component name="pattern_generator" plugin="herdt_pattern_generator">
      <param name="robot" value="sim/robots/hrp2/robot.xml"/>
      <param name="step_height" value="0.07"/>
      <param name="scene" value="$(scene)"/>
    </component>
    <component name="detector" plugin="fcl_contact_detector">
      <param name="robot" value="sim/robots/hrp2/robot.xml"/>
      <param name="sole_grid" value="5 3"/>
      <param name="scene" value="$(scene)"/>
    </component>
    <component name="stack" plugin="dynamic_task_stack">
      <param name="robot" value="sim/robots/hrp2/robot.xml"/>
      <param name="step_height" value="0.07"/>
      <param name="kp_com" value="20"/>
    </component>
    <component name="solver" plugin="$(solver)"/>
    <component name="recorder" plugin="walk_recorder">
      <param name="output" value="build/walk_slope"/>
      <param name="duration_hint" value="30"/>
    </component>
  </process>
</deployment>
