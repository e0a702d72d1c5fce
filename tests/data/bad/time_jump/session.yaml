session: time_jump
device: sma_wire
ambient_c: 23.0
protocol:
  kind: current
  unit: A
  steps:
  - - 0.0
    - 0.0
  - - 1.0
    - 0.45
sensors:
  logger:
    file: log.csv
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
