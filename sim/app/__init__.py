"""The composition root: the quadsitl command line and everything that wires fc, sim and gcs together."""
