"""Synthetic recordings in the real file layouts (FORMATS.md), with their ground truth.

Every file written here says it is synthetic, with the generator's name, version and seed.
"""

from marsecli import __version__

GENERATOR_VERSION = __version__
