#!/usr/bin/python3
"""Writes the launch file of a team: the simulator, one follower.launch or leader.launch per
robot of a world file (any number of each, in its own namespace, named as in the world), and
the base station, which discovers them (each announces itself on /team/members) and waits for
all of them before the first frame. roslaunch has no loops, so the robots of the world file
become includes here.

  scripts/team_launch.py <world.yaml> <out.launch>

The written launch takes the args of demo.launch that apply to a team: seed, output_dir,
exit_when_done, respawn, checkpoints, link, link_queue_dir, lockstep, realtime_factor,
wait_for_nodes, levels_from_world. Each robot whose route is `cmd_vel` drives itself. The
first leader's 2.5D map tells the base station where robots change level (or, with
levels_from_world:=true or no leader, the world file); every leader's 2.5D map goes to
<output_dir>/<leader>/, each robot's checkpoint to <output_dir>/checkpoint_<robot>/.
"""
import sys
from xml.sax.saxutils import quoteattr

import yaml


def robots_of(world_file):
    with open(world_file) as f:
        world = yaml.safe_load(f)
    robots = world.get("robots") if isinstance(world, dict) else None
    if not isinstance(robots, list) or not robots:
        raise ValueError("%s: no robots list" % world_file)
    out = []
    for i, robot in enumerate(robots):
        if not isinstance(robot, dict) or "name" not in robot or robot.get("kind") not in ("follower", "leader"):
            raise ValueError("%s: robots[%d] needs a name and kind follower or leader" % (world_file, i))
        out.append((str(robot["name"]), robot["kind"], robot.get("route") == "cmd_vel"))
    return out


def yaml_list(items):
    return "[" + ", ".join(items) + "]"


def team_launch(world_file):
    robots = robots_of(world_file)
    names = [name for name, _, _ in robots]
    leaders = [name for name, kind, _ in robots if kind == "leader"]
    acks = ["/%s/frame_done" % name for name in names] + ["/base_station/frame_done"]
    waits = ["/%s/%s" % (name, "points" if kind == "leader" else "ground_truth") for name, kind, _ in robots]
    lines = [
        "<!-- Written by scripts/team_launch.py from %s: do not edit. -->" % world_file,
        "<launch>",
        '  <arg name="world_file" default=%s/>' % quoteattr(world_file),
        '  <arg name="seed" default="1"/>',
        '  <arg name="output_dir"/>',
        '  <arg name="exit_when_done" default="true"/>',
        '  <arg name="respawn" default="true"/>',
        '  <arg name="checkpoints" default="true"/>',
        '  <arg name="link" default="false"/>',
        '  <arg name="link_queue_dir" default=""/>',
        '  <arg name="lockstep" default="true"/>',
        '  <arg name="realtime_factor" default="0.0"/>',
        '  <arg name="wait_for_nodes" default="[]"/>',
        '  <arg name="levels_from_world" default="%s"/>' % ("false" if leaders else "true"),
        '  <arg name="linked" value="$(eval \'%s\' if arg(\'link\') else \'[]\')"/>' % yaml_list(names),
        '  <include file="$(find multilevel_mapping)/launch/sim.launch">',
        '    <arg name="world_file" value="$(arg world_file)"/>',
        '    <arg name="seed" value="$(arg seed)"/>',
        '    <arg name="lockstep" value="$(arg lockstep)"/>',
        '    <arg name="realtime_factor" value="$(arg realtime_factor)"/>',
        '    <arg name="lockstep_acks" value="%s"/>' % yaml_list(acks),
        '    <arg name="wait_for_topics" value="%s"/>' % yaml_list(waits),
        '    <arg name="wait_for_nodes" value="$(arg wait_for_nodes)"/>',
        '    <arg name="link_robots" value="$(arg linked)"/>',
        "  </include>",
    ]
    for name, kind, drive in robots:
        lines += [
            '  <include file="$(find multilevel_mapping)/launch/%s.launch">' % kind,
            '    <arg name="robot" value="%s"/>' % name,
        ]
        if kind == "follower":
            lines.append('    <arg name="drive" value="%s"/>' % ("true" if drive else "false"))
        else:
            lines.append('    <arg name="export_dir" value="$(arg output_dir)/%s"/>' % name)
        lines += [
            '    <arg name="link" value="$(arg link)"/>',
            '    <arg name="link_queue_dir" value="$(eval arg(\'link_queue_dir\') + \'/%s\' if arg(\'link_queue_dir\') else \'\')"/>' % name,
            '    <arg name="wait_for_downlink" value="$(eval arg(\'link\') and arg(\'lockstep\'))"/>',
            '    <arg name="checkpoints" value="$(arg checkpoints)"/>',
            '    <arg name="checkpoint_dir" value="$(arg output_dir)/checkpoint_%s"/>' % name,
            '    <arg name="respawn" value="$(eval arg(\'respawn\') and arg(\'checkpoints\'))"/>',
            "  </include>",
        ]
    ramps_robot = leaders[0] if leaders else ""
    lines += [
        '  <include file="$(find multilevel_mapping)/launch/base_station.launch">',
        # No lists: each robot announces itself (role, link) and the base station discovers
        # and localizes it; lockstep starts once all of them are known.
        '    <arg name="robots" value="[]"/>',
        '    <arg name="localized_robots" value="[]"/>',
        '    <arg name="leaders" value="[]"/>',
        '    <arg name="linked_robots" value="[]"/>',
        '    <arg name="wait_for_robots" value="%d"/>' % len(names),
        '    <arg name="output_dir" value="$(arg output_dir)"/>',
        '    <arg name="exit_when_done" value="$(arg exit_when_done)"/>',
        '    <arg name="respawn" value="$(arg respawn)"/>',
        '    <arg name="checkpoints" value="$(arg checkpoints)"/>',
        '    <arg name="checkpoint_dir" value="$(arg output_dir)/checkpoint"/>',
        '    <arg name="level_layout_file" value="$(eval arg(\'world_file\') if arg(\'levels_from_world\') else \'\')"/>',
        '    <arg name="ramps_robot" value="$(eval \'\' if arg(\'levels_from_world\') else \'%s\')"/>' % ramps_robot,
        "  </include>",
        "</launch>",
        "",
    ]
    return "\n".join(lines)


def main(argv):
    if len(argv) != 3:
        sys.stderr.write(__doc__)
        return 2
    try:
        text = team_launch(argv[1])
    except (OSError, ValueError, yaml.YAMLError) as e:
        sys.stderr.write("team_launch: %s\n" % e)
        return 1
    with open(argv[2], "w") as f:
        f.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
