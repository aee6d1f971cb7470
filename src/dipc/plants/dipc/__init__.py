"""The paper's plant: the cart with two links (Albahkali, eq. (1)-(4) with the errata) — its scalar
equations (``_physics``), the array-friendly model, the parameters, the compiled kernels of the
plant contract and the MJCF export."""
