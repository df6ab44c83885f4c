"""Ingest of real recordings: Kinect v2 skeletons, Myo armbands, NinaPro DB5 (docs/formats.md)."""
