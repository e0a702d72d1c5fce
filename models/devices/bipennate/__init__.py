"""``bipennate_rotary`` (seed 001): the device and its parts.

- ``rotary``: the device (parameters, setup, simulate, headlines);
- ``setup``: the rig's geometry from the manifest and the spring's compiled constants;
- ``stepper``: the compiled time stepper of one spring (heat balance, kinetics, closures);
- ``reference``: a second implementation, the rate form under LSODA (the stepper's oracle).
"""
