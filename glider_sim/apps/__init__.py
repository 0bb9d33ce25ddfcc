"""Applications on top of everything: the CLI, bringup, comparison studies and sweeps, plots."""
