"""``python -m ppsfda_fast``: the ``ppsfda`` command line."""

from ppsfda_fast.cli.main import main

main()
