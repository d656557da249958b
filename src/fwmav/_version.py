"""The package version (one place: the package, the cache key and saved files read it)."""

__version__ = "0.1.0"
