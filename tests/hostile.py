"""The one assertion of the hostile-input tables (``tests/test_*hostile*.py``): a public call
given a hostile input raises the toolbox's own error (a ``ToolboxError`` of the expected class,
its message matching a pattern that names the argument) and emits no warning on the way (a
numpy ``RuntimeWarning`` from 0/0 or an overflow would mean the input reached the arithmetic)."""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import Any

import pytest

from ocp.errors import ToolboxError


def assert_toolbox_error(call: Callable[[], Any], error: type[Exception], pattern: str) -> None:
    """``call()`` raises ``error`` (a ``ToolboxError``) matching ``pattern``, warning-free."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")           # no RuntimeWarning either
        with pytest.raises(error, match=pattern) as info:
            call()
    assert isinstance(info.value, ToolboxError)
