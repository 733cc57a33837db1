# The shutdown of shutdown.yaml on a line with a cold stretch (600-700 m, twice
# the loss; config/models/pipeline_span.yaml) and a sensor in it: the
# controller acts on the coldest sensed point, there, not on the outlet.
scenario:
  plant: ../models/pipeline_span.yaml
  sample_period_s: 10
  duration_s: 64800
  setpoint_c: 80
  initial_temperature_c: 80
  flow_m_s:
    - [0, 0.5]
    - [3600, 0.5]
    - [4200, 0.0]
    - [57600, 0.0]
    - [58200, 0.5]
  operating_modes:
    - [0, maintain]
    - [3600, shutdown_hold]
    - [43200, preheat]
    - [57600, maintain]
  protection_c: 25
  margin_k: 5
  hold_offset_k: 1
  preheat_rate_k_per_h: 15
  sensors: [outlet, 650]
