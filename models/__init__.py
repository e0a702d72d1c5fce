"""SMA physics: parameters, protocols, constitutive laws, thermal models, elements and devices.

Pure functions of parameters and inputs; nothing here opens a file or imports another project
package. numba's on-disk cache is the application's to set up (``calib.numba_cache``).
"""
