"""Paths of the real third-party files in ../shared/data/external (read in place, never copied)."""

from __future__ import annotations

from smacal_testing import REPO, SHARED  # noqa: F401  (REPO is re-exported to the tests)

EXTERNAL = (SHARED / "data" / "external").resolve()
REACT = EXTERNAL / "maestrolab_SMA-REACT" / "input" / "preprocessor_samples"
THESIS = EXTERNAL / "spikelucky_master_thesis_matlab"
MUSCLE = EXTERNAL / "maestrolab_calibration_matlab" / "data"
TDMS = EXTERNAL / "npTDMS" / "nptdms" / "test" / "data"
ROSBAG = EXTERNAL / "ros2_rosbag2"
MCAP_RES = ROSBAG / "rosbag2_tests" / "resources" / "mcap"
CDR_TEST = MCAP_RES / "cdr_test" / "cdr_test_0.mcap"
WRONG_ENCODING = MCAP_RES / "wrong_rmw_test" / "wrong_rmw_test_0.mcap"
INSTRON = EXTERNAL / "confluentmedical_nitinol-bayes-cal" / "data" / "QoI_expt_load.csv"
