<?xml version="1.0"?>
<!-- The HRP-2-class humanoid standing on flat ground under the inverse-dynamics stack of tasks:
     plant -> dynamic_task_stack (decoupled dynamics, dynamics / unilateral forces / CoM /
     waist / posture levels) -> hqp_cascade (torques of eq. 8 through the output map) -> plant. -->
<deployment name="stand_inverse_dynamics" period="0.001" mode="lockstep" duration="10" root=".."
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
    <component name="stack" plugin="dynamic_task_stack">
      <param name="robot" value="sim/robots/hrp2/robot.xml"/>
    </component>
    <component name="solver" plugin="hqp_cascade"/>
  </process>
</deployment>
