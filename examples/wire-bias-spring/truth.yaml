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
  displacement:
    column: x_mm
    unit: mm
    noise_1sigma: 0.005
    resolution: 0.001
    raw_offset: 0.0
  temperature:
    column: T_C
    unit: degC
    noise_1sigma: 0.3
    resolution: 0.1
    raw_offset: 0.0
  current:
    column: I_A
    unit: A
    noise_1sigma: 0.001
    resolution: 0.001
    raw_offset: 0.0
