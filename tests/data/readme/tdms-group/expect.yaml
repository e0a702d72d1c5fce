# daq.tdms holds one uint8 channel: 0, 1, 1, 0, 1 (written with npTDMS' TdmsWriter)
channels:
  command: {samples: 5, unit: "1", first: 0.0, last: 1.0}
