<!-- One leader robot's pipeline, in the robot's namespace. export_dir: where the 2.5D map goes
     at the end of a simulated run (empty: nowhere). ramp_model: the camera's ramp detector
     (empty: no detection). -->
<launch>
  <arg name="robot" default="leader"/>
  <arg name="config" default="$(find multilevel_mapping)/config/leader.yaml"/>
  <arg name="export_dir" default=""/>
  <arg name="ramp_model" default="$(find multilevel_mapping)/models/ramp_detector.onnx"/>
  <!-- as in follower.launch: the store-and-forward link to the base station -->
  <arg name="link" default="false"/>
  <arg name="link_queue_dir" default=""/>
  <arg name="wait_for_downlink" default="false"/>
  <!-- as in follower.launch: checkpoints:=true checkpoints the map in checkpoint_dir (an
       absolute folder), journals the inputs and restarts the node when it dies -->
  <arg name="checkpoints" default="false"/>
  <arg name="checkpoint_dir" default=""/>
  <arg name="respawn" default="$(arg checkpoints)"/>
  <group ns="$(arg robot)">
    <node pkg="multilevel_mapping" type="leader_node" name="leader_node" output="screen"
          respawn="$(arg respawn)" respawn_delay="1">
      <rosparam command="load" file="$(arg config)"/>
      <param name="robot_id" value="$(arg robot)"/>
      <param name="export_dir" value="$(arg export_dir)"/>
      <param name="ramp_detector/model" value="$(arg ramp_model)"/>
      <param name="link/enabled" value="$(arg link)"/>
      <param name="link/queue_dir" value="$(arg link_queue_dir)"/>
      <param name="link/wait_for_downlink" value="$(arg wait_for_downlink)"/>
      <param name="checkpoint/dir" value="$(eval arg('checkpoint_dir') if arg('checkpoints') else '')"/>
    </node>
  </group>
</launch>
