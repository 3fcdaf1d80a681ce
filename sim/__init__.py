"""quadsitl simulator: the 6-DOF quadrotor plant, the in-process runner and the `quadsitl` command line."""
