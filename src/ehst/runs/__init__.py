"""Runs as the commands make them: one run into an output folder (``single``), a controller
comparison (``compare``), any scenario file loaded (``loading``: TOML or SSP), and what a
record needs of its table before it is played (``record_check``)."""
