"""The contracts every plant and controller meets, and the registries that name them.

* :class:`~dipc.core.spaces.Space` — names, units, which entries are angles, target, tolerances;
* :class:`~dipc.core.plant.Plant` — physics: kernels for the closed loop, Python faces;
* :class:`~dipc.core.controller.CompiledController` — what a controller hands the closed loop;
* :class:`~dipc.core.layout.Layout` — named blocks of packed arrays.

``docs/architecture.md`` explains them in a page. Nothing here imports a plant, a controller or
the simulator: they import this.
"""

from .layout import Layout

__all__ = ["Layout"]
