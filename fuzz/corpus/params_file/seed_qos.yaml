gearbox_monitor:
  ros__parameters:
    use_sim_time: true
    qos_overrides:
      /shaft_speed:
        subscription:
          depth: 10
          reliability: reliable
    max_speed: 1.5e3
