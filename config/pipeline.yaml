# The shutdown scenario (config/scenarios/shutdown.yaml) through the ROS graph:
# the 'pipeline' plant (the line in finite volumes) with the scenario's flow on
# /pipe/flow, the controller switching operating_mode at the scenario's times
# (`./skintrace param set /ladrc_controller operating_mode ...` switches it too).
#   ./skintrace up --arg config:=config/pipeline.yaml --duration-s 64800
/**/pipe_plant:
  ros__parameters:
    preset: pipeline
    scenario: shutdown
    sample_period_s: 10.0
    f_max_hz: 300.0
    mode: lockstep
    command_timeout_s: 5.0
    republish_period_s: 0.5

/**/ladrc_controller:
  ros__parameters:
    use_sim_time: true
    controller_type: ladrc
    tuning: robust
    plant_preset: pipeline
    sample_period_s: 10.0
    f_max_hz: 300.0
    setpoint_c: 80.0
    scenario: shutdown

/**/frequency_commander:
  ros__parameters:
    use_sim_time: true
    plant_preset: pipeline
    sample_period_s: 10.0
    f_max_hz: 300.0
    inverse: model
    slew_rate_hz_per_s: 0.0
    watchdog_periods: 1.5
