"""quadsitl ground side: mission files, the world model and the ground-station script."""
