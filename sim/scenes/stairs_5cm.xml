<?xml version="1.0"?>
<!-- Stairs: 3 steps up of 5 cm rise and 30 cm tread from x = 0.5 m, a 0.6 m landing at
     0.15 m, then 3 steps down to the ground (x = 2.6 m). 1 m wide. -->
<scene name="stairs_5cm">
  <ground height="0" friction="0.8"/>
  <box name="up_1" position="0.650 0 0.025" size="0.300 1 0.050" friction="0.8"/>
  <box name="up_2" position="0.950 0 0.050" size="0.300 1 0.100" friction="0.8"/>
  <box name="up_3" position="1.250 0 0.075" size="0.300 1 0.150" friction="0.8"/>
  <box name="top" position="1.700 0 0.075" size="0.600 1 0.150" friction="0.8"/>
  <box name="down_1" position="2.150 0 0.050" size="0.300 1 0.100" friction="0.8"/>
  <box name="down_2" position="2.450 0 0.025" size="0.300 1 0.050" friction="0.8"/>
</scene>
