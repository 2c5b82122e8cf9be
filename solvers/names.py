"""Names that CasADi accepts for its Functions, from any user-given label."""

from __future__ import annotations

import re


def casadi_identifier(name: str, prefix: str = "f") -> str:
    """A valid CasADi Function name made from ``name``.

    CasADi takes letters, digits and single underscores, starting with a letter. Every other
    run of characters becomes one underscore (``"bryson-denham"`` -> ``"bryson_denham"``);
    a name that does not start with a letter gets ``prefix + "_"`` in front.
    """
    clean = re.sub(r"[^A-Za-z0-9]+", "_", str(name)).strip("_")
    return clean if clean and clean[0].isalpha() else f"{prefix}_{clean}".rstrip("_")
