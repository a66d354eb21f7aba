"""CLI options built from the rows of :mod:`drill_twin.run.schema`: the flag, its type, unit,
constraint and default come from the table, so ``--help`` and the checks cannot drift from
what the nodes declare. The values are checked by the rows (:func:`check_options`, or
:meth:`RigConfig.check`), not by argparse ``choices``, so a bad one is refused in the nodes'
words."""

from __future__ import annotations

import argparse


def dest(row) -> str:
    """The argparse attribute of a row's flag (``--command-timeout`` -> ``command_timeout``)."""
    return row.flag.lstrip("-").replace("-", "_")


def add_options(parser, names, overrides: dict | None = None, ros_names: bool = False) -> None:
    """One option per named row, in this order. ``overrides`` maps a row name to the
    argparse keywords this command needs otherwise (``{"duration_s": {"default": 100.0}}``);
    ``ros_names``: the help names the node parameter the option sets."""
    from drill_twin.run.schema import param

    overrides = overrides or {}
    for name in names:
        row = param(name)
        text = row.help() if row.choices or row.kind in (str, bool) else \
            f"{row.help()}; {row.constraint(with_unit=False)}"
        if ros_names and row.nodes:
            text += f"; ROS parameter {row.name}"
        kw = {"default": row.rig_default, "help": text}
        if row.kind is bool:
            kw["action"] = "store_true" if not row.rig_default else \
                argparse.BooleanOptionalAction
        elif row.choices:      # checked by the row, not argparse: the nodes' message
            kw["metavar"] = "{" + ",".join(row.choices) + "}"
        else:
            kw["type"] = row.kind
            kw["metavar"] = row.metavar or (row.unit.upper().replace(" ", "_").replace("/", "_")
                                            if row.unit_text else row.name.upper())
        kw.update(overrides.get(name, {}))
        parser.add_argument(row.flag, **kw)


def option_values(args, names) -> dict:
    """The parsed values of the named rows, keyed by their RigConfig attribute."""
    from drill_twin.run.schema import param

    return {param(name).attr: getattr(args, dest(param(name))) for name in names}


def check_options(args, names) -> None:
    """Check the parsed values of the named rows with the rows' own rules (the nodes' words);
    :class:`~drill_twin.cli.common.BadInput` naming the option."""
    from drill_twin.cli.common import bad_input_from
    from drill_twin.run.schema import ParamError, check_values, param

    given = {name: getattr(args, dest(param(name))) for name in names}
    with bad_input_from(ParamError):      # None: not given, the command's own default
        check_values({name: value for name, value in given.items() if value is not None})
