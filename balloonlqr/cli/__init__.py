"""The command line: balloonlqr list, run, verify and book (entry point: :func:`balloonlqr.cli.main.main`)."""
