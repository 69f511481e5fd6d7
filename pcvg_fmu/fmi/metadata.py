"""What every modelDescription of ours says about itself: tool and version, date, author, license, copyright.

``generationDateAndTime`` is the build time in UTC, or ``SOURCE_DATE_EPOCH`` when that is set (the
reproducible-builds convention): two builds with the same ``SOURCE_DATE_EPOCH`` write the same header.  The
date is never part of a build digest (the digests are of the sources), so a rebuild at another time does
not make an FMU stale, and tests that compare model descriptions compare their variables, not this header.
"""
from __future__ import annotations

import os
import time
from pathlib import Path

__all__ = ["DISTRIBUTION", "LICENSE", "COPYRIGHT", "package_version", "generation_date", "generation_tool",
           "header_attributes"]

DISTRIBUTION = "pcvg-fmu"
LICENSE = "MIT"
COPYRIGHT = "Copyright (c) 2026 the pcvg-fmu authors (MIT license)"


def package_version() -> str:
    """pcvg-fmu's version: importlib.metadata, else pyproject.toml's (a source checkout not installed)."""
    from importlib import metadata

    try:
        return metadata.version(DISTRIBUTION)
    except metadata.PackageNotFoundError:
        import re

        text = (Path(__file__).resolve().parents[2] / "pyproject.toml").read_text(encoding="utf-8")
        return re.search(r'^version\s*=\s*"([^"]+)"', text, re.M).group(1)


def generation_date() -> str:
    """xs:dateTime in UTC: ``SOURCE_DATE_EPOCH`` (seconds) if set, else now."""
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    seconds = int(epoch) if epoch and epoch.strip().isdigit() else int(time.time())
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(seconds))


def generation_tool(how: str) -> str:
    """``"pcvg-fmu 0.1.0 (native C build)"``."""
    return f"{DISTRIBUTION} {package_version()} ({how})"


def header_attributes(how: str) -> dict:
    """The header attributes our builds set on the controller side's model descriptions."""
    return {"author": DISTRIBUTION, "version": package_version(), "license": LICENSE, "copyright": COPYRIGHT,
            "generationTool": generation_tool(how), "generationDateAndTime": generation_date()}
