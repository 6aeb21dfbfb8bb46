# rostests: whole pipelines under roslaunch. Unit tests are registered beside their libraries.
add_executable(demo_outputs_test demo_outputs_test.cpp)
target_link_libraries(demo_outputs_test PRIVATE mlm_sim_core mlm_common yaml-cpp GTest::gtest
                      ${catkin_LIBRARIES})
target_include_directories(demo_outputs_test SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
mlm_target_options(demo_outputs_test)

add_rostest(demo_two_level_ramp.test
  ARGS output_dir:=${CMAKE_BINARY_DIR}/rostest_output/demo_two_level_ramp
  DEPENDENCIES demo_outputs_test sim_node follower_node base_station_node)
# The other built-in worlds run to their end in the demo; four_ramps and mezzanine have a leader
# (3D LiDAR), whose pipeline runs beside the follower's.
foreach(world four_ramps mezzanine long_corridor)
  if(world STREQUAL "long_corridor")
    set(leader false)
  else()
    set(leader true)
  endif()
  add_rostest(demo_world.test
    ARGS world:=${world} leader:=${leader}
         output_dir:=${CMAKE_BINARY_DIR}/rostest_output/demo_${world}
    DEPENDENCIES demo_outputs_test sim_node follower_node leader_node base_station_node)
endforeach()

# The follower explores explore_rooms by itself (cmd_vel), with the whole stack.
add_rostest(demo_world.test
  ARGS world:=explore_rooms drive:=true
       output_dir:=${CMAKE_BINARY_DIR}/rostest_output/demo_explore_rooms
  DEPENDENCIES demo_outputs_test sim_node follower_node base_station_node)

# The follower is kidnapped mid-run and the base station is asked for a global localization:
# both must find it again within 30 s.
add_rostest(demo_kidnap_rooms.test
  ARGS output_dir:=${CMAKE_BINARY_DIR}/rostest_output/demo_kidnap_rooms
  DEPENDENCIES demo_outputs_test sim_node follower_node base_station_node)

# leader_node skips bad clouds with a warning naming the problem and maps on.
add_rostest(leader_bad_input.test DEPENDENCIES leader_node)
add_rostest(leader_bad_model.test DEPENDENCIES leader_node)
add_rostest(ramp_goal_relay.test DEPENDENCIES base_station_node)
add_rostest(ramp_goal_team.test DEPENDENCIES base_station_node)
add_rostest(team_discovery.test DEPENDENCIES base_station_node)
# follower_node holds scans that come before its lidar mount is known.
add_rostest(follower_late_mount.test DEPENDENCIES follower_node)
# The simulator holds its first frame for a late recorder (wait_for_nodes).
add_rostest(sim_wait_for_nodes.test DEPENDENCIES sim_node)
# ... and for a lockstep consumer that another node's subscriptions would hide (a recorder).
add_rostest(sim_lockstep_consumer.test DEPENDENCIES sim_node)

# The follower explores a world with no route by itself (cmd_vel) and maps its floor.
add_rostest(follower_explore.test
  DEPENDENCIES sim_node follower_node ${PROJECT_NAME}_generate_messages_py)

mlm_add_gtest(config_files_test mlm_sim_core mlm_follower_core mlm_leader_core mlm_base_station_core)

# The pipeline on a recorded bag instead of the simulator.
add_test(NAME replay_test COMMAND ${PROJECT_SOURCE_DIR}/tests/replay_test.sh ${CMAKE_BINARY_DIR})

# Store-and-forward: a lossy link and a 60 s outage lose no map data (maps equal bit for bit).
add_test(NAME link_outage_test COMMAND ${PROJECT_SOURCE_DIR}/tests/link_outage_test.sh ${CMAKE_BINARY_DIR})

# The base station killed twice mid-run resumes from its checkpoint and journal: the same maps.
add_test(NAME base_station_crash_test
         COMMAND ${PROJECT_SOURCE_DIR}/tests/base_station_crash_test.sh ${CMAKE_BINARY_DIR})

# The follower killed twice mid-run resumes its map, its journal and its link queue: the same
# maps and poses as without crashes.
add_test(NAME follower_crash_test
         COMMAND ${PROJECT_SOURCE_DIR}/tests/follower_crash_test.sh ${CMAKE_BINARY_DIR})

# The leader killed twice mid-run resumes its map, its journal and its link queue: the same
# poses, 2.5D map and merged maps as without crashes.
add_test(NAME leader_crash_test
         COMMAND ${PROJECT_SOURCE_DIR}/tests/leader_crash_test.sh ${CMAKE_BINARY_DIR})

# The demo across three hosts (network namespaces, sshd, launch/multi_machine.launch): the
# follower host's link cut for 30 s mid-run; the same maps and poses as on one machine.
# Needs root, ip netns, openssh-server; skipped (77) without them.
add_test(NAME multi_machine_test
         COMMAND ${PROJECT_SOURCE_DIR}/tests/multi_machine_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(multi_machine_test PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)

# Teams through scripts/team_launch.py, discovered by the base station: four_robots (one
# leader, three followers) with every robot's own and localization figures, eight_robots (two
# leaders, six followers) with the localization figures and its real-time factor; both the
# merged maps, the base station's CPU, one follower per ramp.
add_test(NAME team_test COMMAND ${PROJECT_SOURCE_DIR}/tests/team_test.sh ${CMAKE_BINARY_DIR} four_robots)
add_test(NAME team_eight_test COMMAND ${PROJECT_SOURCE_DIR}/tests/team_test.sh ${CMAKE_BINARY_DIR} eight_robots)
set_tests_properties(team_eight_test PROPERTIES TIMEOUT 1500)

# The leader's pipeline on mezzanine without ROS: odometry ATE and the 2.5D map's figures.
add_test(NAME leader_map_offline_test
         COMMAND ${PROJECT_SOURCE_DIR}/tests/leader_map_offline_test.sh ${CMAKE_BINARY_DIR})

# The base station's localizer on a simulated world without ROS: tracking, global, kidnap.
add_test(NAME localize_offline_test
         COMMAND ${PROJECT_SOURCE_DIR}/tests/localize_offline_test.sh ${CMAKE_BINARY_DIR})
