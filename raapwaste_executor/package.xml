<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>raapwaste_executor</name>
  <version>0.1.0</version>
  <description>Executes manipulation plans on the robot controller and gripper, monitoring tracking.</description>
  <maintainer email="maintainers@raapwaste.org">RaapWaste maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>raapwaste_msgs</exec_depend>

  <exec_depend>action_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>raapwaste_runtime</exec_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
