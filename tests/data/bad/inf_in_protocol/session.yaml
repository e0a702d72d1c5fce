session: inf_in_protocol
device: sma_wire
ambient_c: 23.0
protocol:
  kind: current
  unit: A
  file: supply.csv
  column: I_A
  time:
    column: t_s
    unit: s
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
