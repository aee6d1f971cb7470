"""Data shipped with dipc: ``dfki/``, DFKI's identified models and a few of their recorded
logs (BSD 3-Clause, their LICENSE and a README naming the source beside them).

``python -m dipc.data`` prints the folder of the DFKI files (for shell commands).
"""

from __future__ import annotations

from pathlib import Path

#: the folder of DFKI's files
DFKI = Path(__file__).resolve().parent / "dfki"
