"""``albahkali``: the paper's controller (Albahkali et al., Sec. IV–V) on the DIPC.

* :mod:`.control` — the laws' Python faces, the LQR design and the controller classes
  (:class:`~dipc.SwingUpController`, :class:`~dipc.SwingUpConfig`, ``LQRController`` …);
* :mod:`._core` — the laws (Case I, Case II, the approach, the LQR) and the supervisor of
  Sec. V as compiled scalar kernels, its mode rules shared with ``impulse``
  (:mod:`dipc.controllers._supervisor`);
* :mod:`._compiled` — the supervisor (and the ROA study's watched catch) in the controller
  contract's compiled form, which the one closed loop binds.

The old import paths ``dipc.control``, ``dipc._control_core`` and
``dipc.controllers._albahkali_kernels`` are these modules under their old names.
"""
