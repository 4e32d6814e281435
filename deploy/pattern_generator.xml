<?xml version="1.0"?>
<!-- The walking pattern generator alone, in real time: steer it with `foothold walk` and
     watch `foothold echo walking_reference`. -->
<deployment name="pattern_generator" period="0.001" mode="realtime" duration="0" root=".."
            xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
            xsi:noNamespaceSchemaLocation="deployment.xsd">
  <process name="walk">
    <component name="pattern_generator" plugin="herdt_pattern_generator">
      <param name="robot" value="sim/robots/hrp2/robot.xml"/>
    </component>
  </process>
</deployment>
