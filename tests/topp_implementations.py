"""A fixture shared by the TOPP test files: every test runs twice, with the compiled TOPP
kernel (``ocp.timing.kernel``, where a C compiler is found) and with the numpy passes it
replaces (the same results). Import it into a test module to apply it to every test there."""

from __future__ import annotations

import pytest

from ocp.timing import kernel


@pytest.fixture(autouse=True, params=["kernel", "numpy"])
def passes_implementation(request, monkeypatch):
    """``"kernel"`` or ``"numpy"``: the implementation of the passes in this run."""
    if request.param == "numpy":
        monkeypatch.setattr(kernel, "library", lambda: None)
    return request.param
