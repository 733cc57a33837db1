# The paper's line (the 'pipeline' preset) with a 100 m stretch from 600 m to
# 700 m that loses heat twice as fast (a free span, a shallow burial, or gas
# collected at a high point): at zero flow it is the coldest part of the line
# and cools with half the time constant. --plant config/models/pipeline_span.yaml
model:
  type: pipeline
  name: pipeline_span
  loss_sections:
    - [600.0, 700.0, 2.0]
