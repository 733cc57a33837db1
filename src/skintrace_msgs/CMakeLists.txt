cmake_minimum_required(VERSION 3.8)
project(skintrace_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/HeatingPower.msg"
  "msg/FrequencyCommand.msg"
  "msg/ControllerState.msg"
  "msg/PlantState.msg"
  "msg/AppliedHeating.msg"
  "msg/FlowMeasurement.msg"
  "msg/HeatingEnable.msg"
  "msg/LimiterInputs.msg"
  "msg/LimiterState.msg"
  "srv/ResetTrip.srv"
  "srv/ResetLimiter.srv"
  DEPENDENCIES std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
