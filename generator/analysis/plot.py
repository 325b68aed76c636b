"""A trajectory against time: ``simulate --plot`` and :meth:`Trajectory.plot`.

One axis per unit (states, outputs and inputs sharing a unit share an
axis), its label the unit in brackets after the names plotted on it, the
time axis ``t [s]``; drawn with matplotlib's Agg backend (no display), and
written as PNG atomically (:func:`generator.core.fileio.write_bytes`).
Without a choice of variables: every state and output of the first
:data:`MAX_AXES` units; a choice is checked (known names, at most
:data:`MAX_VARS` of at most :data:`MAX_AXES` units).
"""
import io

import numpy as np

from ..core import fileio
from ..core.errors import UnknownNameError, ValueTypeError

#: Most variables on one figure, and most axes (units).
MAX_VARS, MAX_AXES = 64, 8


def plot_names(traj, vars=None):
    """The names plotted: ``vars`` (a list or a comma-separated string of
    states, outputs or inputs of ``traj``, checked: :func:`check_names`) or
    every state and output, those of the first :data:`MAX_AXES` units."""
    known = list(traj.names) + list(traj.output_names or []) + list(traj.input_names or [])
    if vars is not None:
        return check_names(vars, known, traj.units)
    units = traj.units or {}
    names = list(traj.names) + list(traj.output_names or [])
    first = list(dict.fromkeys(units.get(n, "-") for n in names))[:MAX_AXES]
    return [n for n in names if units.get(n, "-") in first][:MAX_VARS]


def check_names(vars, known, units=None, where=""):
    """``vars`` (list or comma-separated string) names only ``known`` ones,
    at most :data:`MAX_VARS` of at most :data:`MAX_AXES` units; returns the list."""
    names = [v.strip() for v in vars.split(",")] if isinstance(vars, str) else list(vars)
    if not names or any(not isinstance(n, str) or not n for n in names):
        raise ValueTypeError(f"plot variables must be names of states, outputs or inputs, got {vars!r}")
    if len(names) > MAX_VARS:
        raise ValueTypeError(f"{len(names)} plot variables, at most {MAX_VARS}")
    for n in names:
        if n not in known:
            raise UnknownNameError("state, output or input", n, known, where)
    n_units = len({(units or {}).get(n, "-") for n in names})
    if n_units > MAX_AXES:
        raise ValueTypeError(f"the plot variables have {n_units} units, at most {MAX_AXES} (one axis each): "
                             "name fewer")
    return names


def plot_trajectory(traj, vars=None, path=None, title=None):
    """The matplotlib Figure of ``vars`` of ``traj`` against time (see the
    module docstring); written to ``path`` as PNG if given."""
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    names = plot_names(traj, vars)
    units = traj.units or {}
    groups = {}
    for n in names:
        groups.setdefault(units.get(n, "-"), []).append(n)
    fig = Figure(figsize=(8, 2.2 + 2.0 * len(groups)), dpi=100)
    axes = fig.subplots(len(groups), 1, sharex=True, squeeze=False)[:, 0]
    for ax, (unit, members) in zip(axes, groups.items()):
        for n in members:
            ax.plot(traj.t, np.asarray(traj.series(n), float), label=n)
        shown = ", ".join(members) if len(members) <= 3 else f"{len(members)} values"
        ax.set_ylabel(f"{shown} [{unit}]")
        ax.grid(True, alpha=0.3)
        if len(members) > 1:
            ax.legend(fontsize=7, loc="best")
    axes[-1].set_xlabel("t [s]")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    if path is not None:
        buf = io.BytesIO()
        fig.savefig(buf, format="png")
        fileio.write_bytes(path, buf.getvalue())
    return fig
