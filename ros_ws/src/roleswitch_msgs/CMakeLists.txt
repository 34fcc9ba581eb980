cmake_minimum_required(VERSION 3.8)
project(roleswitch_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Blob.msg"
  "msg/Blobs.msg"
  "msg/Triggers.msg"
  "msg/Role.msg"
  "msg/BehaviourEvent.msg"
  "msg/BehaviourState.msg"
  "msg/RobotStatus.msg"
  "msg/WorldStatus.msg"
  "msg/MarkerRequest.msg"
  "srv/SetDeadPole.srv"
  DEPENDENCIES std_msgs geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
