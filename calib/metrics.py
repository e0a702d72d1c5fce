"""Agreement between measured and simulated channels: RMSE, NRMSE (RMSE / range), R^2."""

from __future__ import annotations

import numpy as np

from calib.result import ChannelMetrics


def channel_metrics(measured: np.ndarray, simulated: np.ndarray) -> ChannelMetrics:
    """RMSE [unit of the channel], NRMSE = RMSE / (max - min of measured), R^2 = 1 - SSres/SStot."""
    measured = np.asarray(measured, dtype=float)
    error = np.asarray(simulated, dtype=float) - measured
    rmse = float(np.sqrt(np.mean(error**2)))
    span = float(np.ptp(measured))
    ss_tot = float(np.sum((measured - measured.mean()) ** 2))
    return ChannelMetrics(
        rmse=rmse,
        nrmse=rmse / span if span > 0 else float("nan"),
        r2=1.0 - float(np.sum(error**2)) / ss_tot if ss_tot > 0 else float("nan"),
        n=int(measured.size),
    )
