"""Analysis of recorded runs: error metrics (``metrics``), Welch spectra (``spectra``),
response spectra (``response_spectrum``), the paper's comparison tables (``report``) and
figures (``plots``). Pure numpy on recorded columns; nothing here runs an FMU."""
