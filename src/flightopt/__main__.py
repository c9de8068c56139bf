"""``python -m flightopt``: the command line."""

from flightopt.cli import main

main()
