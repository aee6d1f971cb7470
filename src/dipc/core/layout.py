"""Declared array layouts: named blocks of a packed float array instead of hand-numbered slots."""

from __future__ import annotations


class Layout:
    """Consecutive named blocks of a 1-D array: ``Layout(("params", 11), ("K", 12))``.

    ``span(name)`` gives the block's (start, stop); ``offset(name)`` its start; ``size`` the
    total length. Compiled kernels read the spans as module constants, so nothing is numbered by
    hand twice.
    """

    def __init__(self, *blocks: tuple[str, int]):
        self.blocks: dict[str, tuple[int, int]] = {}
        at = 0
        for name, n in blocks:
            if name in self.blocks:
                raise ValueError(f"block {name!r} twice in a layout")
            self.blocks[name] = (at, at + int(n))
            at += int(n)
        self.size = at

    def span(self, name: str) -> tuple[int, int]:
        return self.blocks[name]

    def offset(self, name: str) -> int:
        return self.blocks[name][0]

    def names(self) -> tuple[str, ...]:
        return tuple(self.blocks)

    def __repr__(self) -> str:
        return "Layout(" + ", ".join(f"{k}[{a}:{b}]" for k, (a, b) in self.blocks.items()) + ")"
