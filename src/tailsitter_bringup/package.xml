<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tailsitter_bringup</name>
  <version>0.1.0</version>
  <description>Phase files, process orchestration, MCAP recorder, replay, report and the in-process runner.</description>
  <maintainer email="maintainers@users.noreply.example">Tail-sitter SIL maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>tailsitter_sim</exec_depend>
  <exec_depend>tailsitter_wnn_id</exec_depend>
  <exec_depend>tailsitter_awpid</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-pydantic</exec_depend>

  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!-- campaigns: statistics and tables; Ray itself has no rosdep key and comes from requirements.txt (PyPI) -->
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-pandas</exec_depend>
  <exec_depend>python3-tabulate</exec_depend>
  <!-- mcap and rosbags have no rosdep key: pip install -r requirements.txt (pinned) -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
