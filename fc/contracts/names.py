"""The names the command line, the mission file and the parameters share: controllers, APF variants and
estimators. Pure.

Their order is the parameters' integer encoding (SMC_MODE, APF_VARIANT, EKF2_EN).
"""

from __future__ import annotations

from typing import Literal, get_args

ControllerName = Literal["st_smc", "nt_st_smc"]
ApfVariant = Literal["dynamic", "khatib"]
EstimatorName = Literal["truth", "ekf"]  # fc.contracts.estimator_status.EstimatorKind values
CONTROLLERS: tuple[str, ...] = get_args(ControllerName)
APF_VARIANTS: tuple[str, ...] = get_args(ApfVariant)
ESTIMATORS: tuple[str, ...] = get_args(EstimatorName)
ESTIMATOR_PARAM = "EKF2_EN"  # the parameter naming it (int32: the index into ESTIMATORS); read-only
