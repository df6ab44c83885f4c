"""What ``marse inspect`` says of a recording: its layout, how that was recognised, the facts that
matter before ingesting it, and the ingest command to run.

Each recorder family (:mod:`marsecli.ingest.kinect`, :mod:`marsecli.ingest.myo`,
:mod:`marsecli.ingest.ninapro`) describes the paths it recognises; the description is plain
data, so it prints as text or JSON alike.
"""

from dataclasses import asdict, dataclass, field

__all__ = ["REFUSES", "Description"]

#: How a description's warning says that ingest would refuse the recording (what follows is
#: the refusal).
REFUSES = "ingest would refuse: "


@dataclass(frozen=True)
class Description:
    """One recording as ``marse inspect`` reports it.

    Attributes
    ----------
    path
        The file or folder described.
    family
        ``"kinect"``, ``"myo"`` or ``"ninapro"``.
    layout
        The layout's name as ``--layout`` of ``marse synth`` spells it.
    evidence
        How the layout was recognised (the header, the preamble, the file names).
    facts
        Rate, duration, units, gaps, duplicate stamps, tracking quality, saturation, sessions.
    ingest
        What ingest would keep and drop, by cause.
    command
        The exact ingest command for this recording.
    warnings
        Anything a user should know before trusting the data.
    """

    path: str
    family: str
    layout: str
    evidence: str
    facts: dict = field(default_factory=dict)
    ingest: dict = field(default_factory=dict)
    command: str = ""
    warnings: tuple[str, ...] = ()

    def as_dict(self) -> dict:
        """The description as JSON-ready data."""
        return {**asdict(self), "warnings": list(self.warnings)}
