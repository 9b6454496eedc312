"""The model: a mechanism, its frames, and the files it is read from."""
