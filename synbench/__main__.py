"""``python -m synbench`` runs the CLI."""

from synbench.cli import main

main()
