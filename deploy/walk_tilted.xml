<?xml version="1.0"?>
<!-- Past the paper's limit (horizontal surfaces): walk_obstacles.xml's walk, about 2 m straight
     at 0.1 m/s then a slight left turn, over the same seeded obstacles with their tops tilted
     by 0.12 to 0.2 rad (sim/scenes/tilted_obstacles.xml). The pattern generator plans 3D
     footsteps on the scene: a step whose sole fits on a tilted top is planned on it, tilted;
     a step over an obstacle's edge is planned level at the highest point under it.
       script (walking_command) -> pattern_generator (walking_reference)
       plant (robot_state) -> detector (detected_contacts)
       -> stack (hqp_problem, walking_status) -> solver (joint_command) -> plant
       recorder: logs, Figs. 6-8 and the summary at the end of the run. -->
<deployment name="walk_tilted" period="0.001" mode="lockstep" duration="26" root=".."
            xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
            xsi:noNamespaceSchemaLocation="deployment.xsd">
  <!-- Recordings (the record option of foothold run) keep the plant's state at every tick, the
       controller's topics at 100 Hz and the HQP problem at 10 Hz: every sample of the walk
       would be ~0.6 GB (floating-point samples compress about 1.2x), this is ~37 MB.
       The record-all option ignores it. -->
  <!-- The obstacles' seed, for the plant, the pattern generator and the detector: foothold run with
       set seed=5 walks another course; foothold campaign with set seed=1..100 walks many. -->
  <arg name="seed" value="1"/>
  <!-- The HQP solver plugin: hqp_hcod or hqp_cascade (set solver=hqp_cascade). -->
  <arg name="solver" value="hqp_hcod"/>
  <record every="10">
    <topic name="robot_state" every="1"/>
    <topic name="hqp_problem" every="100"/>
  </record>
  <process name="sim">
    <component name="plant" plugin="simbody_plant">
      <param name="robot" value="sim/robots/hrp2/robot.xml"/>
      <param name="scene" value="sim/scenes/tilted_obstacles.xml"/>
      <param name="scene_seed" value="$(seed)"/>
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
      <param name="step_height" value="0.07"/>
      <param name="scene" value="sim/scenes/tilted_obstacles.xml"/>
      <param name="scene_seed" value="$(seed)"/>
    </component>
    <component name="detector" plugin="fcl_contact_detector">
      <param name="robot" value="sim/robots/hrp2/robot.xml"/>
      <param name="sole_grid" value="5 3"/>
      <param name="scene" value="sim/scenes/tilted_obstacles.xml"/>
      <param name="scene_seed" value="$(seed)"/>
    </component>
    <!-- The controller's model has the plant's rotor inertias and joint damping (both read
         them from the URDF), so the torques of eq. (8) realise the accelerations it plans. -->
    <!-- Swing apex 7 cm above the higher of lift-off and landing (the paper's 5 cm is kept on
         flat ground): the obstacles stay lower than the step height, and fewer toes catch an
         obstacle's edge while the foot rises (seeds 1-10: 8 walks complete, 7 with 5 cm). -->
    <component name="stack" plugin="dynamic_task_stack">
      <param name="robot" value="sim/robots/hrp2/robot.xml"/>
      <param name="step_height" value="0.07"/>
      <!-- CoM gain 20 (the paper: 10): landings on obstacle edges push the CoM off its
           trajectory; seeds 1-10 complete 9 walks with 20, 8 with 10. -->
      <param name="kp_com" value="20"/>
    </component>
    <component name="solver" plugin="$(solver)"/>
    <component name="recorder" plugin="walk_recorder">
      <param name="output" value="build/walk_tilted"/>
      <param name="duration_hint" value="26"/>
    </component>
  </process>
</deployment>
