session: graphtec_bad_cell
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
    file: gl.csv
    format: graphtec-gl
    time:
      column: Time
      unit: s
    channels:
      voltage:
        column: CH1
        unit: V
