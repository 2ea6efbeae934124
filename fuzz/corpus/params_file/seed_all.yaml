/gearbox_monitor:
  ros__parameters:
    hardware_id: "gearbox"
    speed_unit: "rad_per_s"
    speed_type: "float64"
    measurement_type: "float64"
    use_sim_time: false
    max_speed: 3141.5926535897934
    diagnostics_period: 1.0
    stale_timeout: 2.0
    alarm.margin: 0.1
    alarm.absolute_limit: 0.0
    alarm.on_delay: 0.5
    alarm.off_delay: 2.0
    alarm.hysteresis: 0.05
    alarm.latching: false
    calibration.commissioning: "off"
    calibration.uncalibrated_alarm: "prior"
    calibration.file: ""
    journal_file: ""
    excitation.scale: 1.0
    excitation.deviation: 0.0
    mesh_stiffness.scale: 1.0
    mesh_stiffness.deviation: 0.1
    bearing_stiffness.scale: 1.0
    bearing_stiffness.deviation: 0.1
    bearing_damping.scale: 1.0
    bearing_damping.deviation: 0.1
