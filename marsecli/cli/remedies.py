"""What the command line adds to a library error: the option or command that fixes it.

The library names the problem and, in :attr:`~marsecli.errors.MarseError.remedy`, what the
caller can change; this table says it in the command line's words.
"""

from marsecli.errors import MarseError

__all__ = ["REMEDIES", "error_message"]

#: Remedy key of a library error → what to do on the command line.
REMEDIES: dict[str, str] = {
    "points": "lower --points",
    "restart": "give --restart to start the sweep over",
    "robot": "make it again with the same --robot",
    "arm_layout": "see `marse model show --toml` for the layout",
    "mpc": "give --mpc, a model of `marse tune-mpc`",
    "disturbance": "give --disturbance, a model of `marse train-disturbance`",
    "out": "give another --out",
}


def error_message(exc: MarseError) -> str:
    """The one-line message of ``exc`` with its command-line remedy, when it has one."""
    remedy = REMEDIES.get(exc.remedy or "")
    return f"{exc}; {remedy}" if remedy else str(exc)
