"""Hostile-input testing of the fc: seeded corpora and the in-process target they are fed to."""
