"""The tests, in folders that mirror the package: tests/<name>/ tests pcvg_fmu/<name>; tests/plant_models/ the plant side."""
