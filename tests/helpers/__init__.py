"""Helpers shared by the test modules (``from tests.helpers... import ...``).

Test modules import from here and from ``tests/conftest.py`` fixtures, never from each
other.  ``msolve_reference`` is the independent exact oracle (it imports nothing of
``ppsfda_fast``); ``mechanisms`` builds designs and compares modes with the oracle;
``tolerances`` names the tolerances of the tests that the contracts
(``ppsfda_fast.generated.contracts``) do not have.
"""
