"""The built-in mechanisms (``ppsfda examples``), as TOML files."""
