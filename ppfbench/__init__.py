"""ppfbench."""
