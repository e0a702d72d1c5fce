parameters:
  As: 70.5
  Af: 81.0
  CA: 9200000.0
  h: 96.0
other_parameters: library defaults of sma_wire (calib models)
generator:
  max_step_s: 0.001
  seed: 20261213
sensors:
  force:
    column: F_V
    unit: V
    noise_1sigma: 0.002
    resolution: 0.0003
    raw_offset: -0.012
  temperature:
    column: T_C
    unit: degC
    noise_1sigma: 0.3
    resolution: 0.1
    raw_offset: 0.0
