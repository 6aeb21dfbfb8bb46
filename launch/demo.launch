<!-- Everything on one machine: the simulator, the follower in /follower, the leader in /leader
     (leader:=true, for worlds with a leader robot; scripts/demo.sh sets it), the base station.
     The run ends by itself when the route is done (or at the world's max_sim_time_s);
     outputs go to output_dir. drive:=true: the follower explores by cmd_vel.
     Lockstep (default): as fast as the pipeline allows, the same result on any machine.
     rviz:=true: free-running at realtime_factor (1.0) with rviz showing maps, scans and poses. -->
<launch>
  <arg name="world" default="two_level_ramp"/>
  <arg name="world_file" default="$(find multilevel_mapping)/sim/worlds/$(arg world).yaml"/>
  <arg name="seed" default="1"/>
  <arg name="output_dir" default="$(find multilevel_mapping)/output/$(arg world)"/>
  <arg name="exit_when_done" default="true"/>
  <!-- the base station and the robots restart when they die and resume from their
       checkpoints (the follower's in follower_checkpoint_dir, the leader's in
       leader_checkpoint_dir) -->
  <arg name="respawn" default="true"/>
  <arg name="checkpoints" default="true"/>
  <arg name="checkpoint_dir" default="$(arg output_dir)/checkpoint"/>
  <arg name="follower_checkpoint_dir" default="$(arg output_dir)/checkpoint_follower"/>
  <arg name="leader_checkpoint_dir" default="$(arg output_dir)/checkpoint_leader"/>
  <arg name="rviz" default="false"/>
  <!-- true for worlds whose follower has route: cmd_vel (scripts/demo.sh sets it for them) -->
  <arg name="drive" default="false"/>
  <!-- true for worlds with a leader (3D LiDAR): its pipeline runs, its grids merge, the base
       station localizes it from its pseudo-scan, its 2.5D map goes to output_dir -->
  <arg name="leader" default="false"/>
  <arg name="robots" value="$(eval '[follower, leader]' if arg('leader') else '[follower]')"/>
  <!-- Where the localization lets robots change level: with a leader, the ramps of its 2.5D
       map; without one (or levels_from_world:=true, to compare), the world file's layout -->
  <arg name="levels_from_world" default="false"/>
  <arg name="levels_from_leader" value="$(eval arg('leader') and not arg('levels_from_world'))"/>
  <arg name="lockstep" default="$(eval not arg('rviz'))"/>
  <arg name="realtime_factor" default="$(eval 1.0 if arg('rviz') else 0.0)"/>
  <!-- link:=true: the robots send their grids and poses to the base station over the
       store-and-forward link, which sim_node relays through the world's link model (a perfect
       link when the world has none); link_queue_dir/<robot> keeps each robot's queue on disk -->
  <arg name="link" default="false"/>
  <arg name="link_queue_dir" default=""/>
  <arg name="linked" value="$(eval ('[follower, leader]' if arg('leader') else '[follower]') if arg('link') else '[]')"/>
  <!-- Nodes the first frame waits for besides the pipeline, e.g. "[/recorder]" (record.launch) -->
  <arg name="wait_for_nodes" default="[]"/>

  <include file="$(find multilevel_mapping)/launch/sim.launch">
    <arg name="world_file" value="$(arg world_file)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="lockstep" value="$(arg lockstep)"/>
    <arg name="realtime_factor" value="$(arg realtime_factor)"/>
    <arg name="lockstep_acks" value="$(eval '[/follower/frame_done, /leader/frame_done, /base_station/frame_done]' if arg('leader') else '[/follower/frame_done, /base_station/frame_done]')"/>
    <arg name="wait_for_topics" value="$(eval '[/follower/ground_truth, /leader/points]' if arg('leader') else '[/follower/ground_truth]')"/>
    <arg name="wait_for_nodes" value="$(arg wait_for_nodes)"/>
    <arg name="link_robots" value="$(arg linked)"/>
  </include>
  <include file="$(find multilevel_mapping)/launch/follower.launch">
    <arg name="robot" value="follower"/>
    <arg name="drive" value="$(arg drive)"/>
    <arg name="link" value="$(arg link)"/>
    <arg name="link_queue_dir" value="$(eval arg('link_queue_dir') + '/follower' if arg('link_queue_dir') else '')"/>
    <arg name="wait_for_downlink" value="$(eval arg('link') and arg('lockstep'))"/>
    <arg name="checkpoints" value="$(arg checkpoints)"/>
    <arg name="checkpoint_dir" value="$(arg follower_checkpoint_dir)"/>
    <arg name="respawn" value="$(eval arg('respawn') and arg('checkpoints'))"/>
  </include>
  <include if="$(arg leader)" file="$(find multilevel_mapping)/launch/leader.launch">
    <arg name="robot" value="leader"/>
    <arg name="export_dir" value="$(arg output_dir)"/>
    <arg name="link" value="$(arg link)"/>
    <arg name="link_queue_dir" value="$(eval arg('link_queue_dir') + '/leader' if arg('link_queue_dir') else '')"/>
    <arg name="wait_for_downlink" value="$(eval arg('link') and arg('lockstep'))"/>
    <arg name="checkpoints" value="$(arg checkpoints)"/>
    <arg name="checkpoint_dir" value="$(arg leader_checkpoint_dir)"/>
    <arg name="respawn" value="$(eval arg('respawn') and arg('checkpoints'))"/>
  </include>
  <include file="$(find multilevel_mapping)/launch/base_station.launch">
    <arg name="robots" value="$(arg robots)"/>
    <arg name="localized_robots" value="$(arg robots)"/>
    <arg name="leaders" value="$(eval '[leader]' if arg('leader') else '[]')"/>
    <arg name="linked_robots" value="$(arg linked)"/>
    <arg name="output_dir" value="$(arg output_dir)"/>
    <arg name="exit_when_done" value="$(arg exit_when_done)"/>
    <arg name="respawn" value="$(arg respawn)"/>
    <arg name="checkpoints" value="$(arg checkpoints)"/>
    <arg name="checkpoint_dir" value="$(arg checkpoint_dir)"/>
    <arg name="level_layout_file" value="$(eval '' if arg('levels_from_leader') else arg('world_file'))"/>
    <arg name="ramps_robot" value="$(eval 'leader' if arg('levels_from_leader') else '')"/>
  </include>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz"
        args="-d $(find multilevel_mapping)/launch/demo.rviz"/>
</launch>
