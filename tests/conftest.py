"""Fixtures: `path` runs a test once per evaluation path (see helpers.PATHS). Tests of
one shipped model share an xdist group, so that one worker derives and builds it."""

from __future__ import annotations

import functools
import inspect
import re
from collections.abc import Callable
from pathlib import Path

import pytest

from helpers import MODELS, PATHS

_NAMES = {m.stem for m in MODELS}


@pytest.fixture(params=PATHS)
def path(request) -> str:
    return request.param


def _model_of(item: pytest.Item) -> str | None:
    """The shipped model a parametrized test runs on (a model path or name among its
    parameters, or its id), if any."""
    spec = getattr(item, "callspec", None)
    if spec is None:
        return None
    for value in spec.params.values():
        if isinstance(value, Path) and value.stem in _NAMES:
            return value.stem
        if isinstance(value, str) and value in _NAMES:
            return value
    for part in spec.id.split("-"):
        if part in _NAMES:
            return part
    return None


# a shipped model loaded by name in a test's body: load_model("puma560") or
# ROOT / "models" / "puma560.yaml"
_LOADED = re.compile(r"""load_model\(\s*["'](\w+)["']|["']models["']\s*/\s*["'](\w+)\.yaml""")


def _model_in_body(item: pytest.Item) -> str | None:
    """The one shipped model a test loads in its body, if it loads exactly one (a test
    of several models keeps its own group)."""
    function = getattr(item, "function", None)
    return None if function is None else _model_in_source(function)


@functools.cache
def _model_in_source(function: Callable[..., object]) -> str | None:
    try:
        source = inspect.getsource(function)
    except (OSError, TypeError):
        return None
    names = {a or b for a, b in _LOADED.findall(source)} & _NAMES
    return names.pop() if len(names) == 1 else None


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    # with --dist loadgroup (pyproject's addopts) a group runs on one worker: the model's
    # derivation, lowering and C builds are then made once, not once per worker
    for item in items:
        name = _model_of(item) or _model_in_body(item) or _paths_group(item)
        if name is not None:
            item.add_marker(pytest.mark.xdist_group(name=name))


def _paths_group(item: pytest.Item) -> str | None:
    """For a test run once per evaluation path (the `path` fixture): the test's id
    without the path, so that its paths share one worker and one build of the model."""
    spec = getattr(item, "callspec", None)
    if spec is None or "path" not in spec.params:
        return None
    parts = spec.id.split("-")
    if spec.params["path"] not in parts:
        return None
    parts.remove(spec.params["path"])
    return f"{item.path.name}::{item.originalname}[{'-'.join(parts)}]"
