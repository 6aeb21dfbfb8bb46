# The leader: 3D LiDAR to floor-free 2D edge features, LiDAR odometry, a multi-level 2.5D map and
# one occupancy grid per level (OM_A), and the camera's ramp detector. Each heavy dependency (PCL, OctoMap, Ceres) stays inside
# its own static library and its own translation units; the fragments below define them.
include(cmake/floor_removal.cmake OPTIONAL)
include(cmake/surface_map.cmake OPTIONAL)
include(cmake/lidar_odometry.cmake OPTIONAL)
include(cmake/leader_core.cmake OPTIONAL)
include(cmake/ramp_detector.cmake OPTIONAL)
