<!-- The base station: merges the robots' per-level grids, localizes the robots in them and
     exports the run. Where a robot can change level, one of: ramps_robot, a robot whose 2.5D
     map's ramps (/<robot>/surface_ramps) tell the localizer; level_layout_file, a world file
     whose levels and ramps do; neither: nowhere. -->
<launch>
  <arg name="robots" default="[follower]"/>
  <!-- robots the base station localizes from their 2D <robot>/scan (the leader's pseudo-scan) -->
  <arg name="localized_robots" default="[follower]"/>
  <!-- robots in the paper's leader role (3D LiDAR), for report.json's paper_tables -->
  <arg name="leaders" default="[]"/>
  <!-- Robots whose grids and poses come over the store-and-forward link -->
  <arg name="linked_robots" default="[]"/>
  <arg name="output_dir" default="$(find multilevel_mapping)/output/run"/>
  <!-- end the launch once the finished run is exported -->
  <arg name="exit_when_done" default="false"/>
  <!-- restart the base station when it dies; it resumes from its checkpoint in checkpoint_dir
       (checkpoints:=false: none, a restart starts empty) -->
  <arg name="respawn" default="true"/>
  <arg name="checkpoints" default="true"/>
  <arg name="checkpoint_dir" default="$(arg output_dir)/checkpoint"/>
  <arg name="config" default="$(find multilevel_mapping)/config/base_station.yaml"/>
  <!-- robots that announce themselves on /team/members join too (their nodes do); with
       lockstep, the first frame waits until wait_for_robots robots are known -->
  <arg name="discovery" default="true"/>
  <arg name="wait_for_robots" default="0"/>
  <arg name="level_layout_file" default=""/>
  <arg name="ramps_robot" default=""/>
  <node pkg="multilevel_mapping" type="base_station_node" name="base_station" output="screen"
        respawn="$(arg respawn)" respawn_delay="1" required="$(eval arg('exit_when_done') and not arg('respawn'))">
    <rosparam command="load" file="$(arg config)"/>
    <rosparam param="robots" subst_value="true">$(arg robots)</rosparam>
    <rosparam param="leaders" subst_value="true">$(arg leaders)</rosparam>
    <rosparam param="linked_robots" subst_value="true">$(arg linked_robots)</rosparam>
    <param name="output_dir" value="$(arg output_dir)"/>
    <!-- with respawn, end_when_exported ends the launch: the base station stays up -->
    <param name="exit_when_done" value="$(eval arg('exit_when_done') and not arg('respawn'))"/>
    <param name="checkpoint/dir" value="$(eval arg('checkpoint_dir') if arg('checkpoints') else '')"/>
    <param name="discovery/enabled" value="$(arg discovery)"/>
    <param name="discovery/wait_for_robots" value="$(arg wait_for_robots)"/>
    <param name="localization/level_layout_file" value="$(arg level_layout_file)"/>
    <param name="localization/ramps_robot" value="$(arg ramps_robot)"/>
    <rosparam param="localization/robots" subst_value="true">$(arg localized_robots)</rosparam>
  </node>
  <node if="$(eval arg('exit_when_done') and arg('respawn'))" pkg="multilevel_mapping" type="end_when_exported.py"
        name="end_when_exported" output="screen" required="true"/>
</launch>
