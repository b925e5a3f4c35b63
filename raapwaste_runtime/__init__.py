"""How a RaapWaste node process runs: main(), discovery defaults, parameter declaration."""
