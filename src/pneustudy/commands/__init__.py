"""One module per CLI command; see :mod:`pneustudy.cli` for the protocol."""
