"""Published and data-sheet parameter values, one module per source, each value with its source.

Values are data with provenance (pvlib's habit): ``SET[name] = (value, source)``, in the units of
the parameter table in DESIGN.md (temperatures in degC).
"""
