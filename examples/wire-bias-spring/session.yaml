session: wire-bias-spring
device: sma_wire
description: 'Flexinol-like 0.010 in wire on a 1 N/mm bias spring: full cycle at 620
  mA, then a partial heating at 560 mA (minor loop)'
ambient_c: 23.0
geometry:
  wire:
    diameter_m: 0.000254
    length_m: 0.1
  load:
    kind: bias_spring
    stiffness_n_per_m: 1000.0
    preload_n: 3.0
protocol:
  kind: current
  unit: A
  steps:
  - - 0.0
    - 0.0
  - - 1.0
    - 0.62
  - - 9.0
    - 0.0
  - - 16.0
    - 0.56
  - - 21.5
    - 0.0
sensors:
  logger:
    file: logger.csv
    format: csv
    time:
      column: t_s
      unit: s
    channels:
      displacement:
        column: x_mm
        unit: mm
      temperature:
        column: T_C
        unit: degC
      current:
        column: I_A
        unit: A
