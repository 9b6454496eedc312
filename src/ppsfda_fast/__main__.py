"""``python -m ppsfda_fast``: the ``ppsfda`` command line (which handles the stop signals
before it imports anything heavy: ``ppsfda_fast.signals``)."""

from ppsfda_fast.cli.main import main

main()
