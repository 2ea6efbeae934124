/**:
  ros__parameters:
    alarm:
      margin: 0.1
    hardware_id: "any"
/gearbox_monitor:
  ros__parameters:
    alarm:
      margin: 0.25
      on_delay: 0.5
plant:
  "*":
    ros__parameters:
      alarm:
        latching: true
