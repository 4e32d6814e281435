<?xml version="1.0"?>
<!-- A 10 degree slope: flat ground for 0.5 m in front of the robot, a ramp up 0.8 m long
     (along the slope; it rises 0.139 m), a plateau 0.6 m long at its top, a ramp down as
     long, then flat ground again. The ramps and the plateau are 1 m wide. -->
<scene name="slope_10">
  <ground height="0" friction="0.8"/>
  <ramp name="up" start="0.5 0 0" length="0.8" width="1" slope="0.174533" thickness="0.05" friction="0.8"/>
  <box name="plateau" position="1.587846 0 0.069459" size="0.6 1 0.138919" friction="0.8"/>
  <ramp name="down" start="2.675692 0 0" yaw="3.141592653589793" length="0.8" width="1" slope="0.174533" thickness="0.05" friction="0.8"/>
</scene>
