session: empty_tdms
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
    file: daq.tdms
    format: tdms
    channels:
      voltage:
        column: Group/ch
        unit: V
