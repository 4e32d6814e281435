<?xml version="1.0"?>
<!-- Flat ground at z = 0 (the robot starts at the world origin, facing +x). -->
<scene name="flat">
  <ground height="0" friction="0.8"/>
</scene>
