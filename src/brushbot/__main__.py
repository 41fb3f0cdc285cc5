"""`python -m brushbot` = the `brushbot` command."""

from brushbot.cli.app import main

main()
