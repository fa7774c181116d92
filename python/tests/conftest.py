"""Shared helpers of the package's tests.

The tests run against the installed package (``pip install ./python``), never
the source tree: ``import carrot`` must find the compiled ``carrot._carrot``.
Every dependency they use is required (python/requirements-test.txt): a
missing one fails the import, it is never skipped.
"""

import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def carrot_bin():
    """The CLI binary to compare with: $CARROT_BIN, else target/debug/carrot (built by cargo test)."""
    path = pathlib.Path(os.environ.get("CARROT_BIN", ROOT / "target" / "debug" / "carrot"))
    assert path.exists(), "no carrot binary at %s (build it, or set CARROT_BIN)" % path
    return str(path)
