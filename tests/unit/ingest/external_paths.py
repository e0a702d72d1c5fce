"""Paths of the real third-party files (tests/smacal_testing.py says where each is read from).

Copied folders (licence allows it) are read from tests/data/external; the others from
../shared/data/external, and their tests carry ``requires_shared(PATH)``.
"""

from __future__ import annotations

from smacal_testing import (  # noqa: F401  (re-exported to the tests)
    REPO,
    SHARED,
    SHARED_EXTERNAL,
    external,
    requires_shared,
)

EXTERNAL = SHARED_EXTERNAL  # ../shared/data/external itself (prefer external("...") for a file)
# copied: BSD-3 / MIT / Apache-2.0
REACT = external("maestrolab_SMA-REACT/input/preprocessor_samples")
REACT_INPUT = external("maestrolab_SMA-REACT/input")
HX711 = external("mvsivaselvan_CIE324-Swing-Project/calibration")
ROSBAG = external("ros2_rosbag2")
MCAP_RES = external("ros2_rosbag2/rosbag2_tests/resources/mcap")
CDR_TEST = MCAP_RES / "cdr_test" / "cdr_test_0.mcap"
WRONG_ENCODING = MCAP_RES / "wrong_rmw_test" / "wrong_rmw_test_0.mcap"
INSTRON = external("confluentmedical_nitinol-bayes-cal/data/QoI_expt_load.csv")
# not copied (no licence stated, or LGPL): tests of these need requires_shared(...)
THESIS = external("spikelucky_master_thesis_matlab")
MUSCLE = external("maestrolab_calibration_matlab/data")
TDMS = external("npTDMS/nptdms/test/data")
CALIBRATING = external("maestrolab_calibrating/data")
ASMADA = external("matthewkuner_ASMADA")
