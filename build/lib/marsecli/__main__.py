"""``python -m marsecli`` runs the ``marse`` command line."""

from marsecli.cli import main

main()
