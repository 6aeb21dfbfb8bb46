<!-- One follower robot's pipeline, in the robot's namespace. -->
<launch>
  <arg name="robot" default="follower"/>
  <arg name="config" default="$(find multilevel_mapping)/config/follower.yaml"/>
  <group ns="$(arg robot)">
    <node pkg="multilevel_mapping" type="follower_node" name="follower_node" output="screen">
      <rosparam command="load" file="$(arg config)"/>
      <param name="robot_id" value="$(arg robot)"/>
    </node>
  </group>
</launch>
