session: lvm_header_without_end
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
    file: run.lvm
    format: lvm
    time:
      rate_hz: 10.0
    channels:
      temperature:
        column: Temperature_1
        unit: degC
