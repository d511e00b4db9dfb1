cmake_minimum_required(VERSION 3.8)
project(hesa_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Design.msg"
  "msg/DutyCycle.msg"
  "msg/Evaluation.msg"
  "msg/TwinSample.msg"
  "srv/EvaluateDesign.srv"
  DEPENDENCIES builtin_interfaces std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
