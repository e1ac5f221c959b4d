"""Pieces that plug the env into other MARL libraries (each imports its library lazily)."""
