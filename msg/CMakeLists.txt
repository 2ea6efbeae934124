cmake_minimum_required(VERSION 3.8)
project(gearbox_monitor_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Prediction.msg"
  "msg/AlarmState.msg"
  "msg/UncertainParameter.msg"
  "msg/Measurement.msg"
  "msg/ShaftSpeed.msg"
  "msg/PosteriorSummary.msg"
  "msg/Calibration.msg"
  "msg/Waveform.msg"
  "msg/Keyphasor.msg"
  "msg/OrderTrack.msg"
  "msg/Alert.msg"
  "msg/Diagnosis.msg"
  "msg/DiagnosisHypothesis.msg"
  "msg/VectorAlert.msg"
  DEPENDENCIES std_msgs builtin_interfaces
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
