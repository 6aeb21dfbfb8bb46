<!-- The follower and the base station on a recorded run: the bag's clock instead of the
     simulator's. The bag needs /<robot>/{scan,odom,imu} and /tf_static; with
     /<robot>/initial_pose the base station places the maps, with /<robot>/ground_truth it
     reports ATE, and with /sim/status (a simulated run) it exports by itself at the end;
     otherwise it exports when stopped (Ctrl-C) or on ~export. -->
<launch>
  <arg name="bag"/>
  <arg name="rate" default="1.0"/>  <!-- lockstep:=false only -->
  <arg name="robot" default="follower"/>
  <arg name="output_dir" default="$(find multilevel_mapping)/output/replay"/>
  <arg name="exit_when_done" default="true"/>
  <param name="/use_sim_time" value="true"/>
  <!-- lockstep (default): each scan waits until the follower and the base station acknowledged
       the one before, so the replay maps what the live run did on any machine, as fast as the
       pipeline goes. lockstep:=false: rosbag play at `rate`, like a robot streaming live. -->
  <arg name="lockstep" default="true"/>
  <node if="$(arg lockstep)" pkg="multilevel_mapping" type="play_lockstep.py" name="player"
        output="screen"
        args="--bag $(arg bag) --frame-topics /$(arg robot)/scan
              --acks /$(arg robot)/frame_done /base_station/frame_done
              --ready-topics /$(arg robot)/frame_done /base_station/frame_done"/>
  <!-- Plays once the base station hears the follower and every recorded topic has a
       subscriber, so no first message is lost. -->
  <node unless="$(arg lockstep)" pkg="multilevel_mapping" type="play_when_ready.py" name="player"
        output="screen"
        args="--ready-topics /base_station/frame_done -- --clock --wait-for-subscribers
              -r $(arg rate) $(arg bag)"/>
  <include file="$(find multilevel_mapping)/launch/follower.launch">
    <arg name="robot" value="$(arg robot)"/>
  </include>
  <include file="$(find multilevel_mapping)/launch/base_station.launch">
    <arg name="robots" value="[$(arg robot)]"/>
    <arg name="output_dir" value="$(arg output_dir)"/>
    <arg name="exit_when_done" value="$(arg exit_when_done)"/>
  </include>
</launch>
