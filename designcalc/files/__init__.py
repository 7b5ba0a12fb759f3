"""The edges where data enters and leaves: units (:mod:`.units`), case files (:mod:`.cases`,
their fields :mod:`.fields`), measured records (:mod:`.measured`, their file formats :mod:`.records`), output files
(:mod:`.outputs`, atomic) and the TOML writer (:mod:`.toml`). SI inside, units converted here."""
