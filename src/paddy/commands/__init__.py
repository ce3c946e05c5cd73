"""Subcommands of the `paddy` CLI, one module each (see `paddy.cli.COMMANDS`)."""
