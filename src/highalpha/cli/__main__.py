"""``python -m highalpha.cli``: the ``highalpha`` command."""

from highalpha.cli import main

main()
