<robot name="tree">
  <link name="root"><inertial><mass value="2"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <link name="slider"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0.001" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="tool"/>
  <link name="left"><inertial><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <link name="right"><inertial><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <joint name="slide" type="prismatic"><parent link="root"/><child link="slider"/><axis xyz="0 0 1"/>
    <limit lower="0" upper="0.3" effort="100" velocity="1"/></joint>
  <joint name="mount" type="fixed"><parent link="slider"/><child link="tool"/><origin xyz="0.1 0 0" rpy="1.57 0 0"/></joint>
  <joint name="l" type="revolute"><parent link="tool"/><child link="left"/><axis xyz="0 0.6 0.8"/>
    <limit lower="-1" upper="1" effort="5" velocity="2"/></joint>
  <joint name="r" type="revolute"><parent link="tool"/><child link="right"/><axis xyz="0 0 -1"/>
    <limit lower="-1" upper="1" effort="5" velocity="2"/><mimic joint="l" multiplier="-1"/></joint>
</robot>
