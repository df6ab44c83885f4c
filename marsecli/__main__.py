"""``python -m marsecli`` runs the ``marse`` command line."""

from marsecli.cli import main

if __name__ == "__main__":  # not when a child process of ``marse live`` imports it
    main()
