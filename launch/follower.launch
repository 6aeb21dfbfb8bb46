<!-- One follower robot's pipeline, in the robot's namespace. -->
<launch>
  <arg name="robot" default="follower"/>
  <arg name="config" default="$(find multilevel_mapping)/config/follower.yaml"/>
  <!-- true: the follower drives itself by cmd_vel (frontier exploration, ramp goals) -->
  <arg name="drive" default="false"/>
  <group ns="$(arg robot)">
    <node pkg="multilevel_mapping" type="follower_node" name="follower_node" output="screen">
      <rosparam command="load" file="$(arg config)"/>
      <param name="robot_id" value="$(arg robot)"/>
      <param name="drive" value="$(arg drive)"/>
    </node>
  </group>
</launch>
