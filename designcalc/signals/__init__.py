"""Signal processing of measured or simulated records: Hilbert envelopes, FREEVIB and decay
regression (:mod:`.envelope`), spectrograms (:mod:`.spectrogram`) and measured runs
(:mod:`.measurement`). No file access."""
