<?xml version="1.0"?>
<!-- The HRP-2-class humanoid on flat ground in real time, plant and controller in two
     processes (foothold launch), standing until told to walk with foothold walk: its options
     forward 0.1 (m/s ahead), yaw-rate 0.1 (rad/s, left), stop (back to standing).
     The plant applies its safe command (on_command_loss) until the controller's first command
     and whenever the controller goes quiet (killed, stopped): the robot holds its posture and
     the controller, restarted (foothold run with process control), takes it over again. -->
<deployment name="walk_on_command" period="0.001" mode="realtime" duration="3600" root=".."
            xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
            xsi:noNamespaceSchemaLocation="deployment.xsd">
  <record every="10">
    <topic name="robot_state" every="1"/>
    <topic name="hqp_problem" every="100"/>
  </record>
  <process name="sim" priority="80">
    <component name="plant" plugin="simbody_plant">
      <param name="robot" value="sim/robots/hrp2/robot.xml"/>
      <param name="scene" value="sim/scenes/flat.xml"/>
      <param name="fall_height" value="0.45"/>
      <param name="sole_grid" value="5 3"/>
      <param name="on_command_loss" value="hold"/>
    </component>
  </process>
  <process name="control" priority="80">
    <component name="pattern_generator" plugin="herdt_pattern_generator">
      <param name="robot" value="sim/robots/hrp2/robot.xml"/>
      <!-- A restarted controller plans from where the robot stands, not from its start. -->
      <param name="initial_feet" value="measured"/>
    </component>
    <component name="detector" plugin="fcl_contact_detector">
      <param name="robot" value="sim/robots/hrp2/robot.xml"/>
      <param name="sole_grid" value="5 3"/>
      <param name="scene" value="sim/scenes/flat.xml"/>
    </component>
    <component name="stack" plugin="dynamic_task_stack">
      <param name="robot" value="sim/robots/hrp2/robot.xml"/>
    </component>
    <component name="solver" plugin="hqp_hcod"/>
  </process>
</deployment>
