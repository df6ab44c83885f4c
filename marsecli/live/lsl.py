"""Lab Streaming Layer for marse, kept on this machine.

liblsl reads its configuration when it is first used, from the file ``LSLAPICFG`` names: marse
points it at its own ``lsl_api.cfg`` (beside this module) before pylsl is imported: IPv4 only,
the ``machine`` resolve scope (no multicast or broadcast address in use), the query responder on
127.0.0.1, streams found by asking 127.0.0.1 directly (``KnownPeers``), in marse's own session
(``SessionID = marse-live``: only marse's streams are seen). No liblsl setting places an
outlet's data and service servers (its ``ListenAddress`` covers the query responder only), so
before liblsl's first use marse also holds every socket it opens to the loopback interface
(:mod:`marsecli.live.loopback`): the outlets' servers, the resolver's and the time probes'
sockets all bind 127.0.0.1, and nothing another machine sends reaches them; where that cannot be
done (not Linux), marse refuses to stream, in one line.

Streams (names are options of ``marse live`` and ``marse replay``, with these defaults):

* a Myo armband ``NAME`` publishes ``NAME-EMG`` (8 channels, 200 Hz, raw counts) and
  ``NAME-Orientation`` (4 channels, 50 Hz, a unit quaternion in ``w, x, y, z`` order, as the
  Myo SDK and common Myo→LSL bridges give it; ``--quaternion-order`` for others);
* an LSL-Kinect skeleton publishes ``EuroMov-Mocap-Kinect`` (:data:`LSL_KINECT`: type
  ``MoCap``, 101 double channels at a nominal 15 Hz: ``Timestamp``, the frame's Unix time in ms,
  then ``<Joint>_X``, ``_Y``, ``_Z`` (m, camera space) and ``_Conf`` (the tracking state / 2:
  0 not tracked, 0.5 inferred, 1 tracked) of the Kinect v2's 25 joints in ``JointType`` order,
  labelled so in the stream's ``<channels>`` description; every field but the time 0 when no
  body is selected), as KarimaBak/LSL-KinectV2 declares it;
* marse publishes ``marse-reference`` (a channel per joint, 1 kHz, the joint reference, rad)
  and ``marse-state`` (two per joint, 1 kHz, the arm's measured joint positions, rad, then
  velocities, rad/s).
"""

import os
from dataclasses import dataclass
from types import ModuleType

from marsecli.errors import InputError
from marsecli.io.package import package_file
from marsecli.live.loopback import hold_to_loopback

__all__ = [
    "CONFIG",
    "LSL_KINECT",
    "SESSION_ID",
    "StreamSpec",
    "inlet",
    "myo_streams",
    "outlet",
    "pylsl",
]

#: The liblsl configuration marse uses (module docstring).
CONFIG = package_file("marsecli.live", "lsl_api.cfg")
#: The LSL session of marse's streams (``[lab] SessionID`` of :data:`CONFIG`).
SESSION_ID = "marse-live"


def pylsl() -> ModuleType:
    """pylsl, with liblsl configured by :data:`CONFIG` (set before its first use)."""
    os.environ["LSLAPICFG"] = str(CONFIG)
    import pylsl as lsl
    from pylsl.lib import lib

    hold_to_loopback(lib)
    return lsl


@dataclass(frozen=True)
class StreamSpec:
    """One stream: its LSL name, content type, channel count and nominal rate (Hz)."""

    name: str
    kind: str
    channels: int
    rate: float


#: LSL-Kinect's skeleton stream (module docstring).
LSL_KINECT = StreamSpec("EuroMov-Mocap-Kinect", "MoCap", 101, 15.0)


def myo_streams(
    armband: str, emg_suffix: str = "-EMG", orientation_suffix: str = "-Orientation"
) -> tuple[StreamSpec, StreamSpec]:
    """The EMG and orientation streams of the Myo armband named ``armband``."""
    return (
        StreamSpec(armband + emg_suffix, "EMG", 8, 200.0),
        StreamSpec(armband + orientation_suffix, "Orientation", 4, 50.0),
    )


def inlet(spec: StreamSpec, timeout: float):
    """An inlet of the stream ``spec.name`` on this machine, its channel count checked; refused
    in one line when no such stream appears within ``timeout`` s or its layout is not the
    spec's. The inlet does not recover a lost stream: a stream that goes away raises pylsl's
    ``LostError`` on the next pull."""
    lsl = pylsl()
    found = lsl.resolve_byprop("name", spec.name, 1, timeout)
    if not found:
        raise InputError(
            f"no LSL stream '{spec.name}' on this machine within {timeout:g} s; start the "
            "bridge (or `marse replay SESSION --as-lsl`) first, or give the stream's name"
        )
    info = found[0]
    if info.channel_count() != spec.channels:
        raise InputError(
            f"LSL stream '{spec.name}' has {info.channel_count()} channels; {spec.kind} "
            f"streams have {spec.channels}"
        )
    stream = lsl.StreamInlet(info, max_buflen=30, recover=False)
    stream.open_stream(timeout)
    return stream


def outlet(spec: StreamSpec, source: str, labels: list[str], unit: str):
    """An outlet publishing ``spec`` on this machine (float64 channels)."""
    lsl = pylsl()
    info = lsl.StreamInfo(spec.name, spec.kind, spec.channels, spec.rate, "double64", source)
    info.set_channel_labels(labels)
    info.set_channel_units([unit] * spec.channels)
    return lsl.StreamOutlet(info, chunk_size=0, max_buffered=60)
