<?xml version="1.0"?>
<!-- The pybullet_data mug (meshes copied from pybullet_data/objects, zlib licence) with a
     realistic mass and inertia: a thin-walled ceramic mug of 0.25 kg (wall 0.19 kg, bottom
     0.04 kg, handle 0.02 kg). Link frame at the centre of the bottom, handle along +y. -->
<robot name="mug">
  <link name="base_link">
    <contact>
      <lateral_friction value="0.5"/>
      <spinning_friction value="1.0"/>
    </contact>
    <inertial>
      <origin xyz="0 0.0058 0.0425"/>
      <mass value="0.25"/>
      <inertia ixx="5.10e-4" ixy="0" ixz="0" iyy="4.10e-4" iyz="-1.08e-5" izz="4.54e-4"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0"/>
      <geometry>
        <mesh filename="mug.obj"/>
      </geometry>
      <material name="mug">
        <color rgba="1 0.2 0.2 1"/>
      </material>
    </visual>
    <collision>
      <origin xyz="0 0 0"/>
      <geometry>
        <mesh filename="mug_col.obj"/>
      </geometry>
    </collision>
  </link>
</robot>
