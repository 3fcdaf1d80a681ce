"""Platform helpers: the compiled cores (mypyc) and their switch."""
