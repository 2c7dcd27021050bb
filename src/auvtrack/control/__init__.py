"""Controllers (PID, FAPID, FLC, DFFL) and stability certificates."""
