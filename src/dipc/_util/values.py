"""Values of the configuration files (scenarios): numbers and expressions of ``pi``, checked
with a one-line :class:`~dipc.ConfigError` naming the key path, and their TOML form."""

from __future__ import annotations

import ast
import difflib
import math
import numbers
import operator

from ..errors import ConfigError, cut, shown


def _err(path: str, value, allowed: str) -> ConfigError:
    return ConfigError(f"{path} = {_show(value)}: must be {allowed}")


def _show(value) -> str:
    if isinstance(value, float) and math.isinf(value):
        return "inf" if value > 0 else "-inf"
    if isinstance(value, dict):
        return "{…}"
    return shown(value)


def close_key(key: str, allowed) -> list:
    """The allowed key closest to ``key`` (difflib), none for a key far longer than any
    allowed one (difflib's tables of a 100 MB key ran out of memory)."""
    allowed = tuple(allowed)
    if len(key) > 2 * max((len(a) for a in allowed), default=0) + 10:
        return []
    return difflib.get_close_matches(key, allowed, n=1, cutoff=0.6)


_BINOPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
           ast.Div: operator.truediv, ast.Pow: operator.pow}
_UNOPS = {ast.UAdd: operator.pos, ast.USub: operator.neg}
_NAMES = {"pi": math.pi, "inf": math.inf, "nan": math.nan}  # nan: refused later as "not finite"


def parse_number(text: str, path: str = "value") -> float:
    """A number, or an arithmetic expression of numbers and ``pi`` such as ``"-2*pi/3"``."""
    def ev(node):
        if isinstance(node, ast.Expression):
            return ev(node.body)
        if isinstance(node, ast.Constant) and type(node.value) in (int, float):
            return float(node.value)
        if isinstance(node, ast.Name) and node.id.lower() in _NAMES:
            return _NAMES[node.id.lower()]
        if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
            return _BINOPS[type(node.op)](ev(node.left), ev(node.right))
        if isinstance(node, ast.UnaryOp) and type(node.op) in _UNOPS:
            return _UNOPS[type(node.op)](ev(node.operand))
        raise ValueError
    try:
        if len(text) > 100:
            raise ValueError
        return float(ev(ast.parse(text.strip(), mode="eval")))
    except (ValueError, SyntaxError, ZeroDivisionError, OverflowError, TypeError):
        raise _err(path, text, "a number or an expression of numbers and pi like '-pi/2'") from None


def _number(path: str, v, expr: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float, str)):
        raise _err(path, v, "a number")
    if isinstance(v, str):
        if not expr:
            raise _err(path, v, "a number (not a string)")
        return parse_number(v, path)
    return float(v)


def _integer(path: str, v) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        if isinstance(v, float) and v.is_integer():
            return int(v)
        raise _err(path, v, "an integer")
    return v


def _numbers(path: str, v, n: int | None, expr: bool = False) -> tuple:
    if not isinstance(v, (list, tuple)):
        raise _err(path, v, f"a list of {n} numbers" if n else "a list of numbers")
    if n is not None and len(v) != n:
        raise _err(path, list(v), f"a list of exactly {n} numbers")
    return tuple(_number(f"{path}[{i}]", x, expr) for i, x in enumerate(v))


#: a TOML basic string's escapes: the quote, the backslash and the control characters
_TOML_ESCAPES = {ord('"'): '\\"', ord("\\"): "\\\\",
                 **{c: f"\\u{c:04X}" for c in (*range(0x20), 0x7F)}}


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, numbers.Integral):   # numpy's integers too, which settings take
        return str(int(v))
    if isinstance(v, numbers.Real):   # (TOML's nan, inf, -inf: Python's own words for them)
        return repr(float(v)) if math.isfinite(v) else str(float(v))
    if isinstance(v, str):
        return '"' + v.translate(_TOML_ESCAPES) + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"no TOML form for {type(v).__name__}")


def toml_loads(text: str, source: str) -> dict:
    """TOML text as a dict (a byte-order mark is not TOML: dropped); a syntax error is one line
    naming ``source``. tomllib, or tomli on Python 3.10."""
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        try:
            import tomli as tomllib  # type: ignore[no-redef]
        except ModuleNotFoundError:
            raise ConfigError("reading TOML files on Python 3.10 needs 'tomli' (pip install "
                              "tomli), or use Python ≥ 3.11") from None
    try:
        return tomllib.loads(text.removeprefix("\ufeff"))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{source}: not valid TOML: {exc}") from None


def set_dotted(data: dict, overrides: dict, unknown) -> dict:
    """``data`` (a scenario in the file layout) with dotted keys changed: ``"duration"`` at the
    top, ``"controller.k3"`` in a table; ``unknown(key, value)`` makes the error of any other."""
    for key, value in overrides.items():
        parts = key.split(".")
        if len(parts) == 1:
            data[key] = value
        elif len(parts) == 2 and parts[0] in ("params", "plant", "controller", "sim", "rig"):
            data.setdefault(parts[0], {})[parts[1]] = value
        else:
            raise unknown(key, value)
    return data


def unknown_key(path: str, key: str, value, allowed, sections: dict | None = None) -> ConfigError:
    """An unknown key, with the closest allowed key suggested, or else the section of
    ``sections`` (name -> its keys) it belongs to."""
    allowed = tuple(allowed)
    full = cut(f"{path}.{key}" if path else key)
    hint = ""
    close = close_key(key, allowed)
    if close:
        hint = f"; did you mean '{(path + '.') if path else ''}{close[0]}'?"
    elif sections:
        homes = [s for s, keys in sections.items() if key in keys and s != path]
        if homes:
            hint = "; it belongs in " + " or ".join(f"[{h}] ('{h}.{key}')" for h in homes)
    where = f"[{path}]" if path else "the top level"
    return ConfigError(f"{full} = {_show(value)}: unknown key{hint} (allowed in {where}: "
                       f"{', '.join(allowed)})")


def check_keys(path: str, table, allowed, sections: dict | None = None) -> None:
    if not isinstance(table, dict):
        raise _err(path, table, f"a table [{path}]")
    for k, v in table.items():
        if k not in allowed:
            raise unknown_key(path, k, v, allowed, sections)


def state_of(v, names: tuple, path: str = "initial_state", example: str = "") -> tuple:
    """A state from a scenario value: a list in ``names``' order, a table by name, or a text
    ``"a,b,…"``; numbers or expressions of ``pi``."""
    if isinstance(v, dict):
        check_keys(path, v, names)
        missing = [n for n in names if n not in v]
        if missing:
            raise ConfigError(f"{path}.{missing[0]}: missing (the [{path}] table "
                              f"needs all of {', '.join(names)})")
        return tuple(_number(f"{path}.{n}", v[n], expr=True) for n in names)
    if isinstance(v, str):
        return state_of_text(v, names, path, example)
    if not isinstance(v, (list, tuple)) or len(v) != len(names):
        raise _err(path, v, f"{len(names)} numbers [{', '.join(names)}] or a table")
    return tuple(_number(f"{path}.{n}", x, expr=True) for n, x in zip(names, v, strict=True))


def state_of_text(text: str, names: tuple, path: str = "initial_state", example: str = "") -> tuple:
    """``"a,b,…"`` (numbers or expressions like ``-pi/2``) → a state in ``names``' order."""
    parts = text.replace(";", ",").split(",")
    if len(parts) != len(names) or any(not p.strip() for p in parts):
        raise _err(path, text, f"{len(names)} comma-separated numbers {','.join(names)}"
                   + (f" (e.g. {example})" if example else ""))
    return tuple(parse_number(p, f"{path}.{n}") for p, n in zip(parts, names, strict=True))

