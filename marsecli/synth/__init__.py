"""Synthetic recordings in the real file layouts (docs/formats.md), with their ground truth.

Every file written here says it is synthetic, with the generator's name, version and seed.
"""

from marsecli import __version__

GENERATOR_VERSION = __version__
#: Unix time at which synthetic recordings start (2024-01-01 00:00 UTC); each seed adds an hour.
EPOCH = 1_704_067_200.0
