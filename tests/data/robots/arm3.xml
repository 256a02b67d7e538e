<mujoco model="arm3">
  <!-- A small 3-joint arm for the tests: a user's own robot file, not shipped. -->
  <worldbody>
    <body name="base" pos="0 0 0">
      <geom type="cylinder" size="0.08 0.05" pos="0 0 0.05" mass="2"/>
      <body name="link1" pos="0 0 0.1">
        <joint name="j1" type="hinge" axis="0 0 1" range="-170 170"/>
        <geom type="capsule" fromto="0 0 0.05 0 0 0.3" size="0.04" mass="1.5"/>
        <body name="link2" pos="0 0 0.3">
          <joint name="j2" type="hinge" axis="0 1 0" range="-120 120"/>
          <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.035" mass="1.0"/>
          <body name="link3" pos="0.3 0 0">
            <joint name="j3" type="hinge" axis="0 1 0" range="-150 150"/>
            <geom type="capsule" fromto="0 0 0 0.25 0 0" size="0.03" mass="0.6"/>
            <site name="tool" pos="0.28 0 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <custom><numeric name="qdot_max" data="1.5 1.5 2.0"/></custom>
</mujoco>
