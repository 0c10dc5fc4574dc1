<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>plate_saturation</name>
  <version>0.1.0</version>
  <description>Nonlinear saturation-control vibration absorber for plates and beams
    (thesis "Nonlinear Control of Plate Vibrations") as a ROS 2 node graph: simulated
    cantilever plate, strain-gage filter, Schmitt-trigger frequency estimator, saturation
    controller and actuator driver, with recording, analysis and placement tools.</description>
  <maintainer email="plate-saturation@example.org">plate_saturation developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
