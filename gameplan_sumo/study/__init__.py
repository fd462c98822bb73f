"""Studies over many runs: sweeps (local pool or Dask), profile evaluation, reports, statistics."""
