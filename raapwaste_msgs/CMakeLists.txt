cmake_minimum_required(VERSION 3.8)
project(raapwaste_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(sensor_msgs REQUIRED)
find_package(trajectory_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/DetectedObject.msg"
  "msg/DetectedObjectArray.msg"
  "msg/GraspCandidate.msg"
  "msg/GraspCandidateArray.msg"
  "msg/GripperCommand.msg"
  "msg/GripperState.msg"
  "msg/JointTolerance.msg"
  "msg/PlanSegment.msg"
  "msg/ManipulationPlan.msg"
  "msg/MaterialCounts.msg"
  "msg/SimEvent.msg"
  "msg/SortingMetrics.msg"
  "msg/PieceClaim.msg"
  "msg/ClaimAnnouncement.msg"
  "srv/GetPlan.srv"
  "srv/CommandGripper.srv"
  "action/FollowJointTrajectory.action"
  "action/ExecutePlan.action"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs sensor_msgs trajectory_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
