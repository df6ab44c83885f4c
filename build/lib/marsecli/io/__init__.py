"""File input and output: HDF5 artifacts (:mod:`.artifacts`) and CSV tables (:mod:`.tables`)."""
