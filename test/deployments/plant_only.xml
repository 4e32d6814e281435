<?xml version="1.0"?>
<!-- A plant alone: its joint_command comes from outside the deployment (interop test). -->
<deployment name="plant_only" period="0.002" mode="realtime" duration="20" root="../..">
  <process name="sim">
    <component name="plant" plugin="simbody_pendulum"/>
  </process>
</deployment>
