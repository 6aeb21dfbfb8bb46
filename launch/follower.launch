<!-- One follower robot's pipeline, in the robot's namespace. -->
<launch>
  <arg name="robot" default="follower"/>
  <arg name="config" default="$(find multilevel_mapping)/config/follower.yaml"/>
  <!-- true: the follower drives itself by cmd_vel (frontier exploration, ramp goals) -->
  <arg name="drive" default="false"/>
  <!-- true: grids and poses also go to the base station over the store-and-forward link;
       link_queue_dir keeps its queue on disk; wait_for_downlink for sim_node's lockstep relay -->
  <arg name="link" default="false"/>
  <arg name="link_queue_dir" default=""/>
  <arg name="wait_for_downlink" default="false"/>
  <!-- checkpoints:=true: the map is checkpointed in checkpoint_dir (an absolute folder, on the
       robot), the inputs journaled, and the node restarts when it dies and goes on with its map
       (with link:=true and no link_queue_dir the queue is kept there too). Without checkpoints
       a restarted follower would start a new map where it stands: no respawn then. -->
  <arg name="checkpoints" default="false"/>
  <arg name="checkpoint_dir" default=""/>
  <arg name="respawn" default="$(arg checkpoints)"/>
  <group ns="$(arg robot)">
    <node pkg="multilevel_mapping" type="follower_node" name="follower_node" output="screen"
          respawn="$(arg respawn)" respawn_delay="1">
      <rosparam command="load" file="$(arg config)"/>
      <param name="robot_id" value="$(arg robot)"/>
      <param name="drive" value="$(arg drive)"/>
      <param name="link/enabled" value="$(arg link)"/>
      <param name="link/queue_dir" value="$(arg link_queue_dir)"/>
      <param name="link/wait_for_downlink" value="$(arg wait_for_downlink)"/>
      <param name="checkpoint/dir" value="$(eval arg('checkpoint_dir') if arg('checkpoints') else '')"/>
    </node>
  </group>
</launch>
