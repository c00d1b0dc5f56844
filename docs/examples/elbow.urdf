<robot name="elbow">
  <link name="base_link"/><link name="shoulder"/><link name="upper_arm"/><link name="forearm"/>
  <link name="tool"/>
  <joint name="waist" type="revolute"><parent link="base_link"/><child link="shoulder"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" effort="10" velocity="2"/></joint>
  <joint name="shoulder" type="revolute"><parent link="shoulder"/><child link="upper_arm"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 1 0"/><limit lower="-1.57" upper="1.57" effort="10" velocity="2"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper_arm"/><child link="forearm"/>
    <origin xyz="0.4 0 0"/><axis xyz="0 1 0"/><limit lower="-2.5" upper="2.5" effort="10" velocity="2"/></joint>
  <joint name="flange" type="fixed"><parent link="forearm"/><child link="tool"/>
    <origin xyz="0.35 0 0"/></joint>
</robot>
