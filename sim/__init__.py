"""quadsitl simulator: the 6-DOF quadrotor plant, the in-process runner and the `quadsitl` command line."""

import fc  # noqa: F401  (first: fc's package import decides compiled or source cores, fc.platform.accel)
