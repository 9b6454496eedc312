"""The ``ppsfda`` command line; each command imports what it needs when it runs."""
