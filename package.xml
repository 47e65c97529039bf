<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>msv_planner</name>
  <version>0.1.0</version>
  <description>Motion planning with the minimum swept-volume metric: geodesics, RRT and a ROS 2 node.</description>
  <maintainer email="msv_planner@example.com">msv_planner developers</maintainer>
  <license>Apache-2.0</license>

  <depend>rclpy</depend>
  <depend>msv_planner_msgs</depend>
  <depend>trajectory_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>shape_msgs</depend>
  <depend>std_msgs</depend>
  <depend>rcl_interfaces</depend>
  <depend>builtin_interfaces</depend>

  <!-- The [project] dependencies of pyproject.toml as rosdep keys (test/test_packaging.py maps
       one to the other); the experiments extra (dask, ompl) is not mirrored. -->
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <exec_depend>coal</exec_depend>
  <exec_depend>casadi-pip</exec_depend>
  <exec_depend>python3-shapely</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-toppra-pip</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <test_depend>action_msgs</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-xdist</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-psutil</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
