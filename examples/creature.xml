<!-- An example of aquaevo's MJCF creature contract (docs/reference/creatures.md): a tadpole-like swimmer.
     Run it with: aquaevo evolve \-\-creature examples/creature.xml
     - the worldbody holds one body, the root ("head"), placed at the task's start; in its frame
       forward is +x and up is +y; it has no joint here, so a free joint is added;
     - every actuator is a velocity servo on a hinge (kv is replaced by the servo rule unless
       [creature] keep_gains = true; forcerange is kept, else creature.motor_torque);
     - sites named eye* are the light sensors, in file order; the site "tip" marks the tail tip;
     - geoms are boxes, spheres and meshes; every geom has the water's density (neutral). -->
<mujoco model="tadpole">
  <compiler angle="degree"/>
  <default>
    <geom density="998.203" contype="2" conaffinity="0" rgba="0.35 0.45 0.3 1"/>
    <joint type="hinge" axis="0 1 0" limited="true" range="-40 40"/>
  </default>
  <asset>
    <!-- a thin, swept caudal fin: a closed, outward-oriented triangle mesh (a wedge) -->
    <mesh name="fin" vertex="0 -0.12 -0.008  0 0.12 -0.008  -0.16 0.16 -0.008  -0.16 -0.16 -0.008
                            0 -0.12 0.008   0 0.12 0.008   -0.16 0.16 0.008   -0.16 -0.16 0.008"
          face="0 2 1  0 3 2  4 5 6  4 6 7  0 1 5  0 5 4  1 2 6  1 6 5  2 3 7  2 7 6  3 0 4  3 4 7"/>
  </asset>
  <worldbody>
    <body name="head">
      <geom name="skull" type="sphere" size="0.09"/>
      <geom name="body" type="box" size="0.12 0.06 0.05" pos="-0.12 0 0"/>
      <site name="eye_left" pos="0.06 0.03 -0.06" size="0.01"/>
      <site name="eye_right" pos="0.06 0.03 0.06" size="0.01"/>
      <body name="tail" pos="-0.24 0 0">
        <joint name="j1"/>
        <geom name="tail" type="box" size="0.1 0.05 0.02" pos="-0.1 0 0"/>
        <body name="fin" pos="-0.2 0 0">
          <joint name="j2" range="-50 50"/>
          <geom name="fin" type="mesh" mesh="fin"/>
          <site name="tip" pos="-0.16 0 0" size="0.01"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <velocity name="m1" joint="j1" kv="1"/>
    <velocity name="m2" joint="j2" kv="1" forcerange="-10 10"/>
  </actuator>
</mujoco>
