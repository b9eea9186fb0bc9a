<?xml version="1.0"?>
<!-- Makes this folder the ROS 1 package "seahelm" for roslaunch (ROS_PACKAGE_PATH=this folder):
     seahelm.launch starts the graph; seahelm_ros1_node runs python3 -m seahelm.ros.ros1. -->
<package format="2">
  <name>seahelm</name>
  <version>0.1.0</version>
  <description>seahelm's node graph on ROS 1</description>
  <maintainer email="seahelm@localhost">seahelm</maintainer>
  <license>BSD-3-Clause</license>
  <exec_depend>rospy</exec_depend>
</package>
