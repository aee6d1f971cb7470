"""The old import path of :mod:`dipc.controllers.albahkali.control` (moved there, issue 20): this name is that module."""

import importlib
import sys

sys.modules[__name__] = importlib.import_module("dipc.controllers.albahkali.control")
