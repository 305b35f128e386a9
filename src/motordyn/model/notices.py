"""Warnings about a robot description: one line each, naming the file and the element.

A caveat found while loading a robot (an inertia that is not physical, a mimic joint loaded as
independent, a planar axis that is not z) is a :class:`ModelWarning`.  It prints as one line,
the same in a script, a notebook and the CLI::

    motordyn:0: ModelWarning: .../go1.urdf: principal moments break the triangle inequality ...: link 'base'

with no source line of motordyn's own beneath it (Python's warnings point at the code that
warned; here the file and the element are the place).  Each message shows once a process under
Python's default filter.  Silence them with
``warnings.filterwarnings("ignore", category=motordyn.ModelWarning)``.
"""

from __future__ import annotations

import warnings

__all__ = ["ModelWarning", "warn_model"]


class ModelWarning(UserWarning):
    """A robot description loaded with a caveat, named by file and element."""


#: the warnings registry of :func:`warn_model` (``"default"``: each message once a process)
_SHOWN = {}


def warn_model(message):
    """Issue ``message`` (``"<file>: <element>: why"``) as a one-line :class:`ModelWarning`.

    Parameters
    ----------
    message : str
        Names the file and the element, and says what was done.
    """
    warnings.warn_explicit(str(message), ModelWarning, filename="motordyn", lineno=0, module="motordyn",
                           registry=_SHOWN)
