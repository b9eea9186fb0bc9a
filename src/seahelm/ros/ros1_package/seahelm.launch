<launch>
  <!-- seahelm's node graph (report Fig. 5) on ROS 1, one process per node, as
       seahelm graph SCENARIO (runtime ros1) starts it. simulator:=false leaves out seahelm's
       simulator (traffic, vessel_sim, sensors, camera) for Njord's: the nodes then step at
       their rates on ROS time instead of in lock step with ours.
       ROS_PACKAGE_PATH must hold this folder (seahelm/ros/ros1_package): see the README, "Run on ROS". -->
  <arg name="scenario" default="paper-single-obstacle"/>
  <arg name="seed" default="0"/>
  <arg name="perception" default=""/>
  <arg name="simulator" default="true"/>
  <arg name="duration" default=""/>
  <arg name="out" default="$(optenv PWD .)/runs/ros1-launch"/>
  <arg name="use_sim_time" default="true"/>
  <param name="/use_sim_time" value="$(arg use_sim_time)"/>

  <arg name="common" value="$(eval arg('scenario') + ' --seed ' + str(arg('seed'))
                              + (' --perception ' + arg('perception') if arg('perception') else ''))"/>
  <arg name="mode" value="" if="$(arg simulator)"/>
  <arg name="mode" value="--free" unless="$(arg simulator)"/>

  <node name="seahelm_simulator" pkg="seahelm" type="seahelm_ros1_node" if="$(arg simulator)"
        required="true" output="screen"
        args="$(eval 'simulator ' + arg('common') + ' --out ' + arg('out')
                     + (' --duration ' + str(arg('duration')) if arg('duration') else ''))"/>
  <node name="sensor_fusion" pkg="seahelm" type="seahelm_ros1_node"
        args="sensor_fusion $(arg common) $(arg mode)"/>
  <node name="perception" pkg="seahelm" type="seahelm_ros1_node"
        args="perception $(arg common) $(arg mode)"/>
  <node name="obstacle_map" pkg="seahelm" type="seahelm_ros1_node"
        args="obstacle_map $(arg common) $(arg mode)"/>
  <node name="path_planner" pkg="seahelm" type="seahelm_ros1_node"
        args="path_planner $(arg common) $(arg mode)"/>
  <node name="path_follower" pkg="seahelm" type="seahelm_ros1_node"
        args="path_follower $(arg common) $(arg mode)"/>
  <node name="safety_control" pkg="seahelm" type="seahelm_ros1_node"
        args="safety_control $(arg common) $(arg mode)"/>
  <node name="inner_loop" pkg="seahelm" type="seahelm_ros1_node"
        args="inner_loop $(arg common) $(arg mode)"/>
</launch>
