"""The old import path of :mod:`dipc.controllers.albahkali._compiled` (moved there, issue 20): this name is that module."""

import importlib
import sys

sys.modules[__name__] = importlib.import_module("dipc.controllers.albahkali._compiled")
