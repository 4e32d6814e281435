<?xml version="1.0"?>
<!-- The random_obstacles course (12 obstacles 4 to 40 mm high in the 2 m corridor in front of
     the robot) with tilted tops: each top is rolled and pitched by 0.12 to 0.2 rad (7 to 11.5
     degrees), each with a random sign, about its centre. Positions, sizes and heights are the
     untilted course's for the same seed. -->
<scene name="tilted_obstacles">
  <ground height="0" friction="0.8"/>
  <random_obstacles name="obstacle" count="12" area="0.3 -0.3 2.3 0.3" footprint="0.08 0.3"
                    height="0.004 0.04" seed="1" friction="0.8" tilt="0.12 0.2"/>
</scene>
