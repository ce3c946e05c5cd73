cmake_minimum_required(VERSION 3.16)
project(paddy_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(diagnostic_msgs REQUIRED)
find_package(action_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/RouteWaypoint.msg"
  "msg/Route.msg"
  "msg/RouteSummary.msg"
  "msg/FieldBoundary.msg"
  "msg/VehicleCommand.msg"
  "msg/TrackingStatus.msg"
  "srv/PlanCoverage.srv"
  "srv/PlanEntryExit.srv"
  "action/PlanCoverage.action"
  DEPENDENCIES action_msgs builtin_interfaces std_msgs geometry_msgs diagnostic_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
