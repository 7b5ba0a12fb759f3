"""Signal processing of measured or simulated records (envelopes, damping identification)."""
