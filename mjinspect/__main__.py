"""``python -m mjinspect`` runs the CLI."""

from mjinspect.cli import main

main()
