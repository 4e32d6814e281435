<?xml version="1.0"?>
<!-- Realtime two-process run used by the lost-peer test. -->
<deployment name="pendulum_realtime" period="0.002" mode="realtime" duration="30" root="../.."
            statistics="true">
  <process name="sim">
    <component name="plant" plugin="simbody_pendulum"/>
  </process>
  <process name="control">
    <component name="controller" plugin="joint_pd">
      <param name="joints" value="2"/>
    </component>
  </process>
</deployment>
