"""The hostile-input corpus (corpus.py, pure) and the `quadsitl fuzz` campaign against a live stack."""
