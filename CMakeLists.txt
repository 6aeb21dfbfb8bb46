cmake_minimum_required(VERSION 3.16)
project(multilevel_mapping C CXX)  # C: VTK (through PCL) asks for MPI::MPI_C

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

include(cmake/CompilerOptions.cmake)

set(MLM_CATKIN_COMPONENTS roscpp rosgraph_msgs std_msgs std_srvs nav_msgs sensor_msgs
    geometry_msgs tf2 tf2_ros message_generation rostest)
find_package(catkin REQUIRED COMPONENTS ${MLM_CATKIN_COMPONENTS})
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)

add_message_files(DIRECTORY msg FILES EdgeFeatures.msg ImageBox.msg ImageBoxArray.msg LevelGrid.msg
                  LineFeature.msg LinkAck.msg LinkPacket.msg LinkUplink.msg MergeStatus.msg RampDetection.msg RampDetections.msg
                  SimStatus.msg SurfaceRamp.msg SurfaceRamps.msg TeamMember.msg Timing.msg)
generate_messages(DEPENDENCIES std_msgs nav_msgs geometry_msgs)

catkin_package(
  CATKIN_DEPENDS message_runtime roscpp rosgraph_msgs std_msgs std_srvs nav_msgs sensor_msgs
                 geometry_msgs tf2 tf2_ros)

# The ROS-free cores first, then the nodes that wrap them.
add_subdirectory(common)
add_subdirectory(sim)
add_subdirectory(follower)
add_subdirectory(leader)
add_subdirectory(base_station)
add_subdirectory(tools)
add_subdirectory(bench)
add_subdirectory(tests)
add_subdirectory(fuzz)
