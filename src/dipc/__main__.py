"""``python -m dipc`` is the ``dipc`` command."""

from .cli import main

main()
