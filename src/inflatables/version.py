"""The package's version (recorded with every result; not part of a cache key)."""

__version__ = "0.6.1"
