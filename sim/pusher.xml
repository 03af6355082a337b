<!-- The pusher scene.  A string.Template filled by ddlc/sim/scene.py from the World (grid
     geometry: the one source of truth) and sim/pusher.toml (physics and looks).  Do not load it
     directly: build it with ddlc.sim.scene.build_model(). -->
<mujoco model="ddlc-pusher">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="$timestep" integrator="implicitfast" gravity="0 0 -9.81" cone="elliptic">
    <flag energy="disable" warmstart="enable"/>
  </option>
  <size memory="2M"/>
  <visual>
    <headlight ambient="0.45 0.45 0.45" diffuse="0.45 0.45 0.45" specular="0 0 0"/>
    <global offwidth="$offwidth" offheight="$offheight"/>
    <quality shadowsize="0"/>
  </visual>
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <worldbody>
    <light directional="true" pos="0 0 2" dir="0 0.3 -1" diffuse="0.35 0.35 0.35" castshadow="false"/>
    <camera name="main" pos="$cam_pos" xyaxes="$cam_xyaxes" fovy="$cam_fovy"/>
    <geom name="table" type="box" pos="$table_pos" size="$table_size" rgba="$table_rgba"/>
$tiles
    <body name="cube" pos="$cube_pos">
      <!-- Rotation locked: two slide joints (x, y), no free joint; the table is modelled by
           joint damping and friction loss, so the cube needs no table contact. -->
      <joint name="cube_x" type="slide" axis="1 0 0" damping="$cube_damping" frictionloss="$cube_frictionloss" range="$range_x"/>
      <joint name="cube_y" type="slide" axis="0 1 0" damping="$cube_damping" frictionloss="$cube_frictionloss" range="$range_y"/>
      <geom name="cube" type="box" size="$cube_size" mass="$cube_mass" rgba="$cube_rgba"/>
    </body>
    <body name="paddle" pos="0 0 0" gravcomp="1">
      <!-- Kinematic paddle: the env overwrites these joints' position AND velocity before
           every physics step, so the contact solver sees the paddle's true velocity and
           friction can carry the cube (a mocap body would have zero velocity). -->
      <joint name="paddle_x" type="slide" axis="1 0 0"/>
      <joint name="paddle_y" type="slide" axis="0 1 0"/>
      <joint name="paddle_z" type="slide" axis="0 0 1"/>
      <geom name="paddle" type="capsule" fromto="0 0 0 0 0 $paddle_length" size="$paddle_radius" mass="$paddle_mass" rgba="$paddle_rgba"/>
      <geom name="paddle_arm" type="cylinder" fromto="0 0 $paddle_length 0 0 $arm_top" size="0.006" mass="0.01" rgba="$paddle_rgba"/>
    </body>
    <geom name="sign_post" type="cylinder" fromto="$post_fromto" size="0.006" rgba="$post_rgba"/>
    <geom name="sign" type="box" pos="$sign_pos" euler="$sign_euler" size="$sign_size" rgba="$sign_rgba" material="unlit"/>
  </worldbody>
  <asset>
    <material name="unlit" emission="1" specular="0" shininess="0" reflectance="0"/>
$meshes
  </asset>
  <contact>
    <pair geom1="paddle" geom2="cube" condim="3" friction="$friction $friction" solref="$solref"/>
  </contact>
</mujoco>
