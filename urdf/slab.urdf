<?xml version="1.0"?>
<!-- The carried slab: 0.5 x 0.5 x 0.02 m, 0.05 kg (the seed paper's object). The mass is set at run
     time by coopenv (the inertia is scaled with it). Its inertial frame is its geometric centre,
     which is the frame the grasp offsets p_i/o are expressed in. -->
<robot name="slab">
  <material name="wood"><color rgba="0.75 0.6 0.4 1.0"/></material>
  <link name="slab">
    <inertial><origin xyz="0 0 0"/><mass value="0.05"/>
      <inertia ixx="0.00104333" ixy="0" ixz="0" iyy="0.00104333" iyz="0" izz="0.00208333"/></inertial>
    <visual><geometry><box size="0.5 0.5 0.02"/></geometry><material name="wood"/></visual>
    <collision><geometry><box size="0.5 0.5 0.02"/></geometry></collision>
  </link>
</robot>
