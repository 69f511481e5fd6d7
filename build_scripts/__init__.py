"""Scripts that build the FMUs into dist/fmus/ (also reachable as `pcvg build`)."""
