"""Plants: frozen parameter dataclasses and pure, batch-first ``derivatives`` functions."""
