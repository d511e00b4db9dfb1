"""
Argument types shared by every command line of the project (ROS-free, no numba).

Here rather than in the ``hesa`` CLI package because the cores' own command lines
(``hesa sweep``'s, ``hesa reproduce``'s) use them too, and outside ``core`` so that an edit
does not change the twin code's digest (``core.revision``).
"""

import argparse

#: The largest value of a message's uint32 field (counts, budgets, ids).
UINT32_MAX = 2**32 - 1


def bounded(kind, low, high=None):
    """
    Return an argparse type: a ``kind`` (int or float) in [low, high] (high None: no cap).

    A value outside is a usage error naming the range (exit 2), before anything starts; NaN
    is never in range.
    """
    def parse(text):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError('%r is not %s' % (
                text, 'an integer' if kind is int else 'a number')) from None
        if not (value >= low and (high is None or value <= high)):
            raise argparse.ArgumentTypeError('%s is outside [%s, %s]' % (
                text, low, 'inf' if high is None else high))
        return value
    parse.__name__ = kind.__name__
    return parse
