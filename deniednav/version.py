"""The package's version, in the base layer so that any module may record it (``pyproject.toml`` holds the same
number; ``tests/test_package.py`` checks that they agree)."""

__version__ = "0.1.0"
