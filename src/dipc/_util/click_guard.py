"""What every option and argument of the ``dipc`` command shares: an empty value is refused.

Click passes ``--plant ''`` on as the empty name and turns ``--out ''`` into ``.`` (the current
folder), so an empty value would silently mean the default or the folder the user stands in.
:func:`refuse_empty_values` walks a command tree once, after every command is added, and gives
each text or path parameter a type that refuses an empty (or blank) value with one line
naming the option: a new option is covered by being added.
"""

from __future__ import annotations

import click


class NonEmpty(click.ParamType):
    """``inner`` (a text or path type) that refuses an empty or blank value."""

    def __init__(self, inner: click.ParamType):
        self.inner = inner
        self.name = inner.name

    def convert(self, value, param, ctx):
        if isinstance(value, str) and not value.strip():
            where = ("give '.' to mean the current folder" if isinstance(self.inner, click.Path)
                     else "give a name" if isinstance(param, click.Argument)
                     else "leave the option out for its default")
            self.fail(f"must not be empty ({where})", param, ctx)
        return self.inner.convert(value, param, ctx)

    def get_metavar(self, *args, **kw):
        return self.inner.get_metavar(*args, **kw)

    def shell_complete(self, ctx, param, incomplete):
        return self.inner.shell_complete(ctx, param, incomplete)

    def to_info_dict(self):
        return self.inner.to_info_dict()


def refuse_empty_values(command: click.Command) -> None:
    """Give every text or path parameter of ``command`` and its subcommands :class:`NonEmpty`."""
    for param in command.params:
        if isinstance(param.type, (click.types.StringParamType, click.Path)):
            param.type = NonEmpty(param.type)
    for sub in getattr(command, "commands", {}).values():
        refuse_empty_values(sub)


__all__ = ["NonEmpty", "refuse_empty_values"]
