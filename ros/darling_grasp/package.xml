<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>darling_grasp</name>
  <version>0.1.0</version>
  <description>
    The darling_grasp nodes: feasibility_node learns DARLING selection maps from grasp
    outcomes and answers grasp-feasibility queries; gripper_sim_node is the simulated
    two-finger gripper of the jammed-finger experiment. Pure Rust (ros2-client over
    RustDDS), built with cargo; launch files, parameter files and the gripper URDF.
  </description>
  <maintainer email="maintainers@darling-grasp.invalid">darling_grasp maintainers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>cargo</buildtool_depend>

  <!-- The nodes carry their own copies of the interfaces; clients use these. -->
  <exec_depend>darling_grasp_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
