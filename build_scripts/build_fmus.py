"""Build every FMU of pcvg-fmu into dist/fmus/: ``python -m build_scripts.build_fmus [--joints 2 6] [--out DIR]``.

A thin entry script: the build is :mod:`pcvg_fmu.fmi.build` (also ``pcvg build``).
"""
import sys

from pcvg_fmu.fmi.build import main

if __name__ == "__main__":
    sys.exit(main())
