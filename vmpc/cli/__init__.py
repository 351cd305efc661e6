"""The `vmpc` command line: the parser and every command's handler."""
