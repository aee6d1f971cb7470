"""``python -m dipc.data``: print the folder of the shipped DFKI files."""

from . import DFKI

print(DFKI)
