"""The ``cacc`` tool: one subcommand per module, each with ``add_subparser`` and ``_do_<cmd>``."""
