"""Results as code (issue 22, item 5): the registry of every thesis comparison and ``empact reproduce``, which
measures it and writes ``docs/results.md``."""
