"""The compacta command line: one module per subcommand (run, compact, resume, deposit, analyze, export,
render, view, campaign), each with add_parser(subparsers); options holds what their parsers share, errors
what their failure reports share, and dispatch builds the top-level parser and runs the command."""


def main(argv=None) -> int:
    """`compacta ARGS` (dispatch.main): the exit status."""
    # Not at the top: `python -m compacta.cli.deposit` runs one subcommand module alone, which importing the
    # package must not have imported already.
    from .dispatch import main as dispatch  # see above
    return dispatch(argv)
