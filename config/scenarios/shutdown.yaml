# A planned shutdown of the paper's 1000 m line and its restart, on the
# 'pipeline' plant (the line in finite volumes; docs/models.md).
#   0 - 1 h      flowing at 0.5 m/s, maintain 80 C at the outlet
#   1 h          the shutdown is announced: shutdown_hold; the flow ramps to 0 over 10 min
#   1 - 12 h     no flow: the line cools with the heating off until the coldest
#                sensed point is near protection + margin, then is held there
#   12 h         preheat at <= 15 K/h towards 80 C; "ready" when there
#   16 h         restart: the flow ramps back to 0.5 m/s over 10 min, maintain
#   16 - 18 h    flowing
scenario:
  plant: pipeline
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
  protection_c: 25        # hydrate formation, typical subsea conditions
  margin_k: 5
  hold_offset_k: 1
  preheat_rate_k_per_h: 15
  sensors: [outlet, midpoint]
