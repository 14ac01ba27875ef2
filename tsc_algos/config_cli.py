"""Command-line options generated from config dataclasses: a default is written once, in the class.

Each field of a config dataclass becomes one option: ``--field-name`` (or a name given in
``names``), destination the field's name, default the field's default, help the field's docstring
(the string literal right after the field in the class source, read with :mod:`ast`). The type
follows the annotation:

============================= =====================================================================
``int``, ``float``, ``str``   one value of that type; ``metadata={"choices": ...}`` on the field
                              restricts it
``bool``                      ``--name`` / ``--no-name``
``tuple[int, ...]``           one or more values (``nargs="+"``), e.g. ``--eval-seeds 1 2 3``
``tuple[str, ...]``           one comma-separated value, ``''`` for none, e.g. ``--components a,b``
============================= =====================================================================

:func:`config_from_args` builds the dataclass back from the parsed namespace. Nothing here imports
torch; the dataclasses are passed in by the caller.
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import itertools
import textwrap
import typing
from collections.abc import Iterable, Mapping


def field_docs(cls: type) -> dict[str, str]:
    """``{field: docstring}`` for the fields of ``cls`` followed by a string literal (whitespace of
    continuation lines folded to single spaces)."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    body = next(node for node in tree.body if isinstance(node, ast.ClassDef)).body
    docs = {}
    for node, nxt in itertools.pairwise(body):
        if (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)
                and isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant)
                and isinstance(nxt.value.value, str)):
            docs[node.target.id] = " ".join(nxt.value.value.split())
    return docs


def refuse_removed(saved: Mapping, kept: Mapping, where: object) -> None:
    """Refuse a checkpoint whose configuration ``saved`` holds a field this version removed at
    another value than ``kept`` (the behaviour it keeps; a field absent from ``saved`` ran as
    kept): resuming it here would train on with other behaviour."""
    gone = {k: saved[k] for k, v in kept.items() if k in saved and saved[k] != v}
    if gone:
        raise ValueError(f"{where} was written with removed options {gone}; resume it with tsc "
                         "at commit 1b72e47, or use another --out")


def with_default(helptext: str | None) -> str:
    """An option's help ending with its default, as every ``tsc`` option's does."""
    return (helptext + " " if helptext else "") + "(default: %(default)s)"


def _comma_list(text: str) -> tuple[str, ...]:
    return tuple(c for c in text.split(",") if c)


def _default(f: dataclasses.Field):
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    raise TypeError(f"field {f.name!r} has no default; config fields need one")


def add_config_options(parser: argparse.ArgumentParser, cls: type, *,
                       names: Mapping[str, str] | None = None,
                       exclude: Iterable[str] = (), defaults: object | None = None) -> list[str]:
    """Add one option per field of dataclass ``cls`` (except ``exclude``) to ``parser``.

    ``names`` maps a field to its option when that is not ``--field-name`` (``{"delta_s":
    "--delta"}``). ``defaults``: an instance of ``cls`` whose values are the options' defaults
    (a preset; default: the class's own). Returns the fields added, in order.
    """
    names = dict(names or {})
    docs = field_docs(cls)
    hints = typing.get_type_hints(cls)
    skip = set(exclude)
    added = []
    for f in dataclasses.fields(cls):
        if f.name in skip:
            continue
        option = names.get(f.name, "--" + f.name.replace("_", "-"))
        default = getattr(defaults, f.name) if defaults is not None else _default(f)
        helptext = docs.get(f.name, "").replace("%", "%%")
        kwargs: dict = {"dest": f.name, "metavar": option.lstrip("-").replace("-", "_").upper(),
                        "help": with_default(helptext)}
        hint = hints[f.name]
        if hint is bool:
            del kwargs["metavar"]
            kwargs.update(action=argparse.BooleanOptionalAction, default=default)
        elif hint in (int, float, str):
            kwargs.update(type=hint, default=default)
        elif typing.get_origin(hint) is tuple and typing.get_args(hint) == (int, ...):
            kwargs.update(type=int, nargs="+", default=list(default))
        elif typing.get_origin(hint) is tuple and typing.get_args(hint) == (str, ...):
            kwargs.update(type=_comma_list, default=",".join(default))
        else:
            raise TypeError(f"{cls.__name__}.{f.name}: no option for type {hint!r}")
        if "choices" in f.metadata:
            kwargs["choices"] = list(f.metadata["choices"])
        parser.add_argument(option, **kwargs)
        added.append(f.name)
    return added


def config_from_args(cls: type, args: argparse.Namespace, **overrides):
    """The ``cls`` instance the parsed options describe (fields absent from ``args`` keep their
    defaults; ``overrides`` win)."""
    values = {f.name: getattr(args, f.name) for f in dataclasses.fields(cls)
              if hasattr(args, f.name)}
    values = {k: tuple(v) if isinstance(v, list) else v for k, v in values.items()}
    return cls(**(values | overrides))
