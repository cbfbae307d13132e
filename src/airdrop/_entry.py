"""The ``airdrop`` console script: Ctrl-C is exit status 130 even while the command line's
libraries (typer, numba, xarray, ...) are still being imported.

:func:`airdrop.cli.main` handles everything once it runs; this wrapper only covers the import
before it, so a Ctrl-C in the first seconds prints ``interrupted`` rather than a traceback.
"""

import sys


def main(argv=None):
    """Entry point of the ``airdrop`` command."""
    try:
        from .cli import main as cli_main
    except KeyboardInterrupt:
        sys.stderr.write("interrupted\n")
        sys.exit(130)
    cli_main(argv)
