"""SMA physics: parameters, protocols, constitutive laws, thermal models, elements and devices.

Pure functions of parameters and inputs; nothing here opens a file or imports ingest or calib.
"""
