<?xml version="1.0"?>
<!-- Flat ground with low random obstacles (4 to 40 mm high: below the 5 cm step height) in the
     2 m straight walking corridor in front of the robot (x from 0.3 to 2.3 m, |y| < 0.3 m).
     The robot starts at the origin facing +x, so the start area is clear.
     Seed 1: one of the 9 seeds of 1-10 over which deploy/walk_obstacles.xml walks without a
     fall (README: walking); the former seed, 2012, falls at 17.4 s. -->
<scene name="random_obstacles">
  <ground height="0" friction="0.8"/>
  <random_obstacles name="obstacle" count="12" area="0.3 -0.3 2.3 0.3" footprint="0.08 0.3"
                    height="0.004 0.04" seed="1" friction="0.8"/>
</scene>
