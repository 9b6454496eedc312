"""Pictures (matplotlib, the ``plot`` extra): the assembly modes and the mode-count map."""
