"""The package version, in one place (imported by dipc and by every module that records it)."""

__version__ = "0.3.0.dev1"
