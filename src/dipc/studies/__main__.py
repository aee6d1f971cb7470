"""``python -m dipc.studies STUDY.toml …`` — the same as ``dipc study``."""

from .cli import main

main()
