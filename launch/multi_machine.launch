<!-- demo.launch across three machines (README, "Several machines"): the simulator and the base
     station on machine `base` (where this roslaunch runs, beside the ROS master), the leader's
     pipeline on machine `leader`, the follower's on machine `follower`. roslaunch starts the
     remote parts over ssh, running env_loader on each remote host (scripts/env_loader.sh:
     the repository's environment there and ROS_IP); the repository, built, must be at the
     same path on every host. A host whose address is this host's (localhost, the defaults) runs
     its part here without ssh: with the defaults this is demo.launch on one machine.
     Lockstep as in demo.launch: the run is the same, to the bit, wherever its parts run;
     lockstep_timeout_s (empty: config/sim.yaml's) is how long the simulator waits for a
     host's acknowledgement before going on without it. -->
<launch>
  <arg name="base_address" default="localhost"/>
  <arg name="leader_address" default="localhost"/>
  <arg name="follower_address" default="localhost"/>
  <!-- ssh login on the remote hosts (empty: the user running roslaunch), its port, and the
       seconds a remote roslaunch may take to start and check in -->
  <arg name="user" default="$(optenv USER)"/>
  <arg name="ssh_port" default="22"/>
  <arg name="timeout" default="30.0"/>
  <arg name="env_loader" default="$(find multilevel_mapping)/scripts/env_loader.sh"/>
  <arg name="lockstep_timeout_s" default=""/>

  <!-- as in demo.launch (mezzanine has a leader and a follower; leader:=false for a world
       without a leader) -->
  <arg name="world" default="mezzanine"/>
  <arg name="world_file" default="$(find multilevel_mapping)/sim/worlds/$(arg world).yaml"/>
  <arg name="seed" default="1"/>
  <arg name="output_dir" default="$(find multilevel_mapping)/output/$(arg world)"/>
  <arg name="exit_when_done" default="true"/>
  <arg name="respawn" default="true"/>
  <arg name="checkpoints" default="true"/>
  <!-- on the base host; the robots' on theirs (absolute folders there), and the leader's
       2.5D map goes to leader_export_dir on the leader's host -->
  <arg name="checkpoint_dir" default="$(arg output_dir)/checkpoint"/>
  <arg name="follower_checkpoint_dir" default="$(arg output_dir)/checkpoint_follower"/>
  <arg name="leader_checkpoint_dir" default="$(arg output_dir)/checkpoint_leader"/>
  <arg name="leader_export_dir" default="$(arg output_dir)"/>
  <arg name="drive" default="false"/>
  <arg name="leader" default="true"/>
  <arg name="robots" value="$(eval '[follower, leader]' if arg('leader') else '[follower]')"/>
  <arg name="levels_from_world" default="false"/>
  <arg name="levels_from_leader" value="$(eval arg('leader') and not arg('levels_from_world'))"/>
  <arg name="link" default="false"/>
  <arg name="link_queue_dir" default=""/>
  <arg name="linked" value="$(eval ('[follower, leader]' if arg('leader') else '[follower]') if arg('link') else '[]')"/>
  <arg name="wait_for_nodes" default="[]"/>

  <!-- A <machine default="true"> is the machine of every node after it (roslaunch keeps it
       past the end of a <group>): each one comes right before the parts that run on it. -->
  <machine if="$(arg leader)" name="leader" address="$(arg leader_address)" user="$(arg user)"
           ssh-port="$(arg ssh_port)" env-loader="$(arg env_loader)" timeout="$(arg timeout)"
           default="true"/>
  <include if="$(arg leader)" file="$(find multilevel_mapping)/launch/leader.launch">
    <arg name="robot" value="leader"/>
    <arg name="export_dir" value="$(arg leader_export_dir)"/>
    <arg name="link" value="$(arg link)"/>
    <arg name="link_queue_dir" value="$(eval arg('link_queue_dir') + '/leader' if arg('link_queue_dir') else '')"/>
    <arg name="wait_for_downlink" value="$(arg link)"/>
    <arg name="checkpoints" value="$(arg checkpoints)"/>
    <arg name="checkpoint_dir" value="$(arg leader_checkpoint_dir)"/>
    <arg name="respawn" value="$(eval arg('respawn') and arg('checkpoints'))"/>
  </include>

  <machine name="follower" address="$(arg follower_address)" user="$(arg user)"
           ssh-port="$(arg ssh_port)" env-loader="$(arg env_loader)" timeout="$(arg timeout)"
           default="true"/>
  <include file="$(find multilevel_mapping)/launch/follower.launch">
    <arg name="robot" value="follower"/>
    <arg name="drive" value="$(arg drive)"/>
    <arg name="link" value="$(arg link)"/>
    <arg name="link_queue_dir" value="$(eval arg('link_queue_dir') + '/follower' if arg('link_queue_dir') else '')"/>
    <arg name="wait_for_downlink" value="$(arg link)"/>
    <arg name="checkpoints" value="$(arg checkpoints)"/>
    <arg name="checkpoint_dir" value="$(arg follower_checkpoint_dir)"/>
    <arg name="respawn" value="$(eval arg('respawn') and arg('checkpoints'))"/>
  </include>

  <machine name="base" address="$(arg base_address)" user="$(arg user)"
           ssh-port="$(arg ssh_port)" env-loader="$(arg env_loader)" timeout="$(arg timeout)"
           default="true"/>
  <include file="$(find multilevel_mapping)/launch/sim.launch">
    <arg name="world_file" value="$(arg world_file)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="lockstep" value="true"/>
    <arg name="realtime_factor" value="0.0"/>
    <arg name="lockstep_acks" value="$(eval '[/follower/frame_done, /leader/frame_done, /base_station/frame_done]' if arg('leader') else '[/follower/frame_done, /base_station/frame_done]')"/>
    <arg name="wait_for_topics" value="$(eval '[/follower/ground_truth, /leader/points]' if arg('leader') else '[/follower/ground_truth]')"/>
    <arg name="wait_for_nodes" value="$(arg wait_for_nodes)"/>
    <arg name="link_robots" value="$(arg linked)"/>
  </include>
  <param if="$(eval arg('lockstep_timeout_s') != '')" name="/sim/lockstep_timeout_s"
         value="$(arg lockstep_timeout_s)" type="double"/>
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
</launch>
