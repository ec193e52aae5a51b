"""``python -m highalpha``: the ``highalpha`` command."""

from highalpha.launch import main

main()
