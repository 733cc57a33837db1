# The paper scenario over the field boundary: the controller and the commander as in
# config/paper.yaml, the converter and the temperature transmitter reached over Modbus
# TCP by converter_bridge and temperature_bridge (field.launch.yaml). The pipe_plant
# section is the simulated field device's pipe model (./skintrace field-sim reads it);
# on a real pipe it is not used. Keys use the /** wildcard like config/paper.yaml.
/**/pipe_plant:
  ros__parameters:
    preset: paper
    sample_period_s: 10.0
    flow_velocity_m_s: 0.5
    disturbance: input
    noise_std_c: 0.0
    noise_seed: 0
    f_max_hz: 300.0

/**/ladrc_controller:
  ros__parameters:
    use_sim_time: true
    controller_type: ladrc
    tuning: robust
    plant_preset: paper
    sample_period_s: 10.0
    f_max_hz: 300.0
    setpoint_c: 80.0

/**/frequency_commander:
  ros__parameters:
    use_sim_time: true
    plant_preset: paper
    sample_period_s: 10.0
    f_max_hz: 300.0
    inverse: model
    slew_rate_hz_per_s: 0.0
    # a field sample reaches the controller only after the converter bridge has read the
    # drive (a Modbus round trip) and reported the interval before: at a high real-time
    # factor on a loaded machine a request can come more than one sample period late, and
    # the commander's 0 Hz watchdog must not act on that
    watchdog_periods: 3.0

/**/converter_bridge:
  ros__parameters:
    use_sim_time: true
    profile: generic
    sample_period_s: 10.0
    f_max_hz: 300.0
    timeout_s: 0.25
    keep_alive_period_s: 0.1
    command_timeout_periods: 3.0

/**/temperature_bridge:
  ros__parameters:
    profile: generic
    sample_period_s: 10.0
    inputs: 3
    voting: median
    disagreement_band_k: 2.0
    timeout_s: 0.25

/**/bag_recorder:
  ros__parameters:
    use_sim_time: true
